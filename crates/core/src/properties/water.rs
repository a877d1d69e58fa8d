//! Water as the medium: viscosity, permittivity, density, refractive index, van Oss
//! surface-tension components and the acid–base decay length, all functions of
//! temperature (SPEC §3), and the resolved [`Water`] state a simulation works with.

use serde::{Deserialize, Serialize};

use super::electrolyte::debye_length;
use crate::colloid::acid_base::SurfaceTension;
use crate::error::{Check, Result};
use crate::units::{ZERO_CELSIUS, celsius};

/// Valid range of the water correlations, °C (liquid water at 1 atm).
pub const VALID_CELSIUS: (f64, f64) = (0.0, 100.0);

/// Absorption frequency of water in the UV used by Lifshitz theory (SPEC §4), Hz.
pub const ABSORPTION_FREQUENCY: f64 = 3.0e15;

/// Checks a temperature (K) against the range of the water correlations and returns it in °C.
fn checked_celsius(temperature: f64) -> Result<f64> {
    let t = Check::new("temperature", "K", temperature).positive()?;
    Check::new("temperature", "K", t).within(
        VALID_CELSIUS.0 + ZERO_CELSIUS,
        VALID_CELSIUS.1 + ZERO_CELSIUS,
    )?;
    Ok(celsius(t))
}

/// Dynamic viscosity (Pa s), Vogel equation η = 1e-3 exp(A + B/(T − C)) with
/// A = −3.7188, B = 578.919 K, C = 137.546 K (SPEC §3, corrected coefficients).
pub fn viscosity(temperature: f64) -> Result<f64> {
    checked_celsius(temperature)?;
    const A: f64 = -3.7188;
    const B: f64 = 578.919;
    const C: f64 = 137.546;
    Ok(1e-3 * (A + B / (temperature - C)).exp())
}

/// Static relative permittivity, Malmberg–Maryott (1956):
/// ε(t) = 87.74 − 0.4008 t + 9.398e-4 t² − 1.41e-6 t³, t in °C (SPEC §3).
pub fn permittivity(temperature: f64) -> Result<f64> {
    let t = checked_celsius(temperature)?;
    Ok(87.74 - 0.4008 * t + 9.398e-4 * t * t - 1.41e-6 * t * t * t)
}

/// Density (kg/m³), Kell (1975) rational polynomial in t (°C) (SPEC §3).
pub fn density(temperature: f64) -> Result<f64> {
    let t = checked_celsius(temperature)?;
    const Q: [f64; 6] = [
        999.839_52,
        16.945_176,
        -7.987_040_1e-3,
        -46.170_461e-6,
        105.563_02e-9,
        -280.542_53e-12,
    ];
    const Q6: f64 = 16.879_850e-3;
    let numerator = Q.iter().rev().fold(0.0, |acc, q| acc * t + q);
    Ok(numerator / (1.0 + Q6 * t))
}

/// Refractive index at λ = 589 nm, IAPWS (1997) formulation (SPEC §3):
/// (n²−1)/(n²+2)/ρ̄ = a0 + a1 ρ̄ + a2 T̄ + a3 λ̄² T̄ + a4/λ̄² + a5/(λ̄²−λ̄_UV²) + a6/(λ̄²−λ̄_IR²) + a7 ρ̄²,
/// solved for n; ρ̄ = ρ/1000 kg/m³, T̄ = T/273.15 K, λ̄ = λ/589 nm.
pub fn refractive_index(temperature: f64) -> Result<f64> {
    let rho = density(temperature)? / 1000.0;
    let tb = temperature / 273.15;
    let l2 = 1.0_f64; // λ̄² at λ = 589 nm
    const A: [f64; 8] = [
        0.244_257_733,
        9.746_344_76e-3,
        -3.732_349_96e-3,
        2.686_784_72e-4,
        1.589_205_70e-3,
        2.459_342_59e-3,
        0.900_704_920,
        -1.666_262_19e-2,
    ];
    const L_UV: f64 = 0.229_202_0;
    const L_IR: f64 = 5.432_937;
    let rhs = A[0]
        + A[1] * rho
        + A[2] * tb
        + A[3] * l2 * tb
        + A[4] / l2
        + A[5] / (l2 - L_UV * L_UV)
        + A[6] / (l2 - L_IR * L_IR)
        + A[7] * rho * rho;
    let lorentz = rhs * rho; // (n²−1)/(n²+2)
    Ok(((1.0 + 2.0 * lorentz) / (1.0 - lorentz)).sqrt())
}

/// Van Oss surface-tension components of water (J/m²), t in °C (SPEC §3):
/// γ⁻ = 36.913 exp(−0.018 t), γ⁺ = 19.08 exp(0.0141 t), γ^LW = 21.8 mJ/m².
pub fn surface_tension(temperature: f64) -> Result<SurfaceTension> {
    let t = checked_celsius(temperature)?;
    Ok(SurfaceTension::from_mj(
        21.8,
        19.08 * (0.0141 * t).exp(),
        36.913 * (-0.018 * t).exp(),
    ))
}

/// Acid–base decay length λ(t) = λ20 + (λ100 − λ20)(t − 20)/80 with λ20 = 0.6 nm,
/// λ100 = 0.2 nm (SPEC §3), m.
pub fn acid_base_decay_length(temperature: f64) -> Result<f64> {
    let t = checked_celsius(temperature)?;
    const L20: f64 = 0.6e-9;
    const L100: f64 = 0.2e-9;
    Ok(L20 + (L100 - L20) * (t - 20.0) / 80.0)
}

/// What a user specifies about the medium: temperature, 1:1 salt concentration and
/// optional overrides of any correlation (every number of SPEC §4's water row is
/// overridable). Serialised verbatim into run configurations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaterConfig {
    /// Temperature, K.
    pub temperature: f64,
    /// Concentration of the 1:1 salt, mol/m³ (= mM).
    pub salt: f64,
    /// Override of the viscosity, Pa s.
    #[serde(default)]
    pub viscosity: Option<f64>,
    /// Override of the relative permittivity.
    #[serde(default)]
    pub permittivity: Option<f64>,
    /// Override of the density, kg/m³.
    #[serde(default)]
    pub density: Option<f64>,
    /// Override of the refractive index.
    #[serde(default)]
    pub refractive_index: Option<f64>,
    /// Override of the UV absorption frequency, Hz.
    #[serde(default)]
    pub absorption_frequency: Option<f64>,
    /// Override of the van Oss components, J/m².
    #[serde(default)]
    pub surface_tension: Option<SurfaceTension>,
    /// Override of the acid–base decay length, m.
    #[serde(default)]
    pub acid_base_decay_length: Option<f64>,
}

impl WaterConfig {
    /// Water at `temperature` (K) with a 1:1 salt at `salt` mol/m³, every property from its correlation.
    pub fn new(temperature: f64, salt: f64) -> Self {
        Self {
            temperature,
            salt,
            viscosity: None,
            permittivity: None,
            density: None,
            refractive_index: None,
            absorption_frequency: None,
            surface_tension: None,
            acid_base_decay_length: None,
        }
    }

    /// Resolves the correlations (and overrides) to a [`Water`] state.
    pub fn resolve(&self) -> Result<Water> {
        let temperature = self.temperature;
        checked_celsius(temperature)?;
        let salt = Check::new("salt", "mol/m^3", self.salt).positive()?;
        let pick =
            |o: Option<f64>, name: &str, unit: &'static str, f: fn(f64) -> Result<f64>| match o {
                Some(v) => Check::new(name, unit, v).positive(),
                None => f(temperature),
            };
        let viscosity = pick(self.viscosity, "viscosity", "Pa s", viscosity)?;
        let permittivity = pick(self.permittivity, "permittivity", "1", permittivity)?;
        let density = pick(self.density, "density", "kg/m^3", density)?;
        let refractive_index = pick(
            self.refractive_index,
            "refractive_index",
            "1",
            refractive_index,
        )?;
        let absorption_frequency = Check::new(
            "absorption_frequency",
            "Hz",
            self.absorption_frequency.unwrap_or(ABSORPTION_FREQUENCY),
        )
        .positive()?;
        let surface_tension = match self.surface_tension {
            Some(s) => crate::materials::checked_surface_tension(s, "water")?,
            None => surface_tension(temperature)?,
        };
        let acid_base_decay_length = pick(
            self.acid_base_decay_length,
            "acid_base_decay_length",
            "m",
            acid_base_decay_length,
        )?;
        Ok(Water {
            temperature,
            salt,
            viscosity,
            permittivity,
            density,
            refractive_index,
            absorption_frequency,
            surface_tension,
            acid_base_decay_length,
            debye_length: debye_length(permittivity, temperature, salt)?,
        })
    }
}

/// Water at one state point with every property resolved (SI).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Water {
    /// Temperature, K.
    pub temperature: f64,
    /// 1:1 salt concentration, mol/m³.
    pub salt: f64,
    /// Dynamic viscosity, Pa s.
    pub viscosity: f64,
    /// Relative permittivity.
    pub permittivity: f64,
    /// Density, kg/m³.
    pub density: f64,
    /// Refractive index at 589 nm.
    pub refractive_index: f64,
    /// UV absorption frequency, Hz.
    pub absorption_frequency: f64,
    /// Van Oss components, J/m².
    pub surface_tension: SurfaceTension,
    /// Acid–base decay length λ, m.
    pub acid_base_decay_length: f64,
    /// Debye length κ⁻¹, m.
    pub debye_length: f64,
}

impl Water {
    /// Water at `temperature` (K) and 1:1 salt `salt` (mol/m³) from the correlations.
    pub fn new(temperature: f64, salt: f64) -> Result<Self> {
        WaterConfig::new(temperature, salt).resolve()
    }

    /// Thermal energy kT, J.
    pub fn thermal_energy(&self) -> f64 {
        crate::units::thermal_energy(self.temperature)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::kelvin;
    use approx::assert_relative_eq;

    #[test]
    fn viscosity_matches_spec_check_values() {
        // SPEC §3: "about 1.00 mPa s at 20 °C and 0.355 mPa s at 80 °C"; the IAPWS 2008
        // reference values are 1.0016 and 0.3544 mPa s. Vogel fit error is < 0.5 %.
        assert_relative_eq!(
            viscosity(kelvin(20.0)).unwrap(),
            1.0016e-3,
            max_relative = 5e-3
        );
        assert_relative_eq!(
            viscosity(kelvin(80.0)).unwrap(),
            0.3544e-3,
            max_relative = 5e-3
        );
        // hand value: exp(−3.7188 + 578.919/(293.15 − 137.546)) = exp(0.0016635) = 1.0016649
        assert_relative_eq!(
            viscosity(kelvin(20.0)).unwrap(),
            1.001_665e-3,
            max_relative = 1e-6
        );
    }

    #[test]
    fn permittivity_malmberg_maryott() {
        // 87.74 − 8.016 + 0.37592 − 0.01128 = 80.08864 at 20 °C; 78.3 at 25 °C (CRC table 78.36)
        assert_relative_eq!(
            permittivity(kelvin(20.0)).unwrap(),
            80.088_64,
            max_relative = 1e-9
        );
        assert_relative_eq!(
            permittivity(kelvin(25.0)).unwrap(),
            78.36,
            max_relative = 1e-3
        );
    }

    #[test]
    fn density_kell() {
        // Kell (1975) table values: 998.2041 kg/m³ at 20 °C, 971.80 at 80 °C, 999.97 at 4 °C
        assert_relative_eq!(
            density(kelvin(20.0)).unwrap(),
            998.2041,
            max_relative = 1e-6
        );
        assert_relative_eq!(density(kelvin(80.0)).unwrap(), 971.80, max_relative = 1e-4);
        assert_relative_eq!(density(kelvin(4.0)).unwrap(), 999.97, max_relative = 1e-5);
    }

    #[test]
    fn refractive_index_iapws() {
        // IAPWS R9-97 gives n relative to vacuum: 1.33336 at 20 °C, 589 nm; the handbook's
        // 1.33299 is relative to air (× n_air = 1.000272 → 1.33335). Cross-checked against the
        // independent `iapws` Python package (_Refractive(998.2041, 293.15, 0.589) = 1.3333575;
        // (971.80, 353.15) = 1.3234116); our density differs from 971.80 by < 1e-4.
        assert_relative_eq!(
            refractive_index(kelvin(20.0)).unwrap(),
            1.333_357_5,
            max_relative = 1e-7
        );
        assert_relative_eq!(
            refractive_index(kelvin(80.0)).unwrap(),
            1.323_411_6,
            max_relative = 1e-5
        );
        assert_relative_eq!(
            refractive_index(kelvin(20.0)).unwrap() / 1.000_272,
            1.33299,
            max_relative = 1e-5
        );
    }

    #[test]
    fn acid_base_components_and_decay_length() {
        let s = surface_tension(kelvin(20.0)).unwrap();
        // 36.913 exp(−0.36) = 25.7535; 19.08 exp(0.282) = 19.08 · 1.325779 = 25.2959 (mJ/m²)
        assert_relative_eq!(s.minus, 25.7535e-3, max_relative = 1e-5);
        assert_relative_eq!(s.plus, 25.2959e-3, max_relative = 1e-5);
        assert_relative_eq!(s.lw, 21.8e-3, max_relative = 1e-12);
        assert_relative_eq!(acid_base_decay_length(kelvin(20.0)).unwrap(), 0.6e-9);
        assert_relative_eq!(acid_base_decay_length(kelvin(100.0)).unwrap(), 0.2e-9);
        assert_relative_eq!(
            acid_base_decay_length(kelvin(80.0)).unwrap(),
            0.3e-9,
            max_relative = 1e-12
        );
    }

    #[test]
    fn temperature_outside_correlations_is_refused() {
        for t in [kelvin(-1.0), kelvin(100.5), 0.0, f64::NAN] {
            let e = viscosity(t).unwrap_err().to_string();
            assert!(e.contains("temperature") && e.contains('K'), "{e}");
        }
        assert!(Water::new(kelvin(101.0), 10.0).is_err());
    }

    #[test]
    fn salt_must_be_positive() {
        let e = Water::new(kelvin(20.0), 0.0).unwrap_err().to_string();
        assert!(
            e.contains("salt") && e.contains("mol/m^3") && e.contains("> 0"),
            "{e}"
        );
    }

    #[test]
    fn overrides_replace_correlations() {
        let mut cfg = WaterConfig::new(kelvin(20.0), 100.0);
        cfg.viscosity = Some(2e-3);
        let w = cfg.resolve().unwrap();
        assert_eq!(w.viscosity, 2e-3);
        assert_relative_eq!(w.permittivity, 80.088_64, max_relative = 1e-9);
        cfg.viscosity = Some(-1.0);
        assert!(cfg.resolve().unwrap_err().to_string().contains("viscosity"));
    }
}
