//! Physical constants, exact SI values of CODATA 2018 (the 2019 SI redefinition)
//! unless noted.

/// Boltzmann constant k (J/K).
pub const BOLTZMANN: f64 = 1.380_649e-23;
/// Elementary charge e (C).
pub const ELEMENTARY_CHARGE: f64 = 1.602_176_634e-19;
/// Avogadro constant N_A (1/mol).
pub const AVOGADRO: f64 = 6.022_140_76e23;
/// Planck constant h (J s).
pub const PLANCK: f64 = 6.626_070_15e-34;
/// Vacuum permittivity ε0 (F/m), CODATA 2018 recommended value (measured since 2019).
pub const VACUUM_PERMITTIVITY: f64 = 8.854_187_812_8e-12;
/// Faraday constant F = e N_A (C/mol).
pub const FARADAY: f64 = ELEMENTARY_CHARGE * AVOGADRO;
/// 0 °C in kelvin.
pub const ZERO_CELSIUS: f64 = 273.15;
/// Reference temperature of the thermo-optic coefficients, T0 = 20 °C (SPEC §2.2), K.
pub const T_REF_OPTICS: f64 = 293.15;

/// Converts a temperature in °C to K.
pub fn kelvin(celsius: f64) -> f64 {
    celsius + ZERO_CELSIUS
}

/// Converts a temperature in K to °C.
pub fn celsius(kelvin: f64) -> f64 {
    kelvin - ZERO_CELSIUS
}

/// Thermal energy kT (J) at temperature `t` (K).
pub fn thermal_energy(t: f64) -> f64 {
    BOLTZMANN * t
}
