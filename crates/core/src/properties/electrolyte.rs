//! The electrolyte: Debye screening length of a 1:1 salt and the Grahame relation
//! between surface charge and surface potential (SPEC §2.3).

use crate::error::{Check, Result};
use crate::units::{AVOGADRO, BOLTZMANN, ELEMENTARY_CHARGE, FARADAY, VACUUM_PERMITTIVITY};

/// Debye length κ⁻¹ = √(ε0 εr kT / (2 e² N_A c)) of a 1:1 salt (m);
/// `concentration` in mol/m³, `temperature` in K.
pub fn debye_length(
    relative_permittivity: f64,
    temperature: f64,
    concentration: f64,
) -> Result<f64> {
    let eps = Check::new("permittivity", "1", relative_permittivity).positive()?;
    let t = Check::new("temperature", "K", temperature).positive()?;
    let c = Check::new("salt", "mol/m^3", concentration).positive()?;
    Ok((VACUUM_PERMITTIVITY * eps * BOLTZMANN * t
        / (2.0 * ELEMENTARY_CHARGE * ELEMENTARY_CHARGE * AVOGADRO * c))
        .sqrt())
}

/// Surface charge density from a titration (SPEC §2.3): σ = (1/3) F ρ_p a E_t (C/m²),
/// i.e. the charge of E_t mol/kg over the particle's mass per area (ρ a/3);
/// `density` kg/m³, `radius` m, `equivalence` mol/kg (0.4 µeq/g = 4e-4 mol/kg).
pub fn titration_charge_density(density: f64, radius: f64, equivalence: f64) -> Result<f64> {
    let rho = Check::new("density", "kg/m^3", density).positive()?;
    let a = Check::new("radius", "m", radius).positive()?;
    let et = Check::new("titration", "mol/kg", equivalence).finite()?;
    Ok(FARADAY * rho * a * et / 3.0)
}

/// Surface potential ψ (V) from the Grahame equation
/// σ = √(8 ε0 εr kT c N_A) sinh(eψ / 2kT), solved exactly: ψ = (2kT/e) asinh(σ / √(8 ε0 εr kT c N_A)).
pub fn grahame_potential(
    charge_density: f64,
    relative_permittivity: f64,
    temperature: f64,
    concentration: f64,
) -> Result<f64> {
    let sigma = Check::new("charge_density", "C/m^2", charge_density).finite()?;
    let eps = Check::new("permittivity", "1", relative_permittivity).positive()?;
    let t = Check::new("temperature", "K", temperature).positive()?;
    let c = Check::new("salt", "mol/m^3", concentration).positive()?;
    let scale = (8.0 * VACUUM_PERMITTIVITY * eps * BOLTZMANN * t * c * AVOGADRO).sqrt();
    Ok(2.0 * BOLTZMANN * t / ELEMENTARY_CHARGE * (sigma / scale).asinh())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::properties::water::permittivity;
    use crate::units::kelvin;
    use approx::assert_relative_eq;

    #[test]
    fn debye_length_of_nacl_at_25c() {
        // Textbook (Israelachvili, Intermolecular and Surface Forces, eq. 14.37):
        // κ⁻¹ = 0.304 nm/√(c/M) at 25 °C → 9.61 nm at 1 mM, 0.961 nm at 100 mM.
        // Here εr(25 °C) = 78.285 from Malmberg–Maryott; agreement within 0.5 %.
        let t = kelvin(25.0);
        let eps = permittivity(t).unwrap();
        assert_relative_eq!(
            debye_length(eps, t, 1.0).unwrap(),
            9.61e-9,
            max_relative = 5e-3
        );
        assert_relative_eq!(
            debye_length(eps, t, 100.0).unwrap(),
            0.961e-9,
            max_relative = 5e-3
        );
        // scales as 1/√c exactly
        let r = debye_length(eps, t, 1.0).unwrap() / debye_length(eps, t, 100.0).unwrap();
        assert_relative_eq!(r, 10.0, max_relative = 1e-12);
    }

    #[test]
    fn titration_charge_hand_value() {
        // σ = 96485.33 · 1000 · 2.5e-6 · 4e-4 / 3 = 0.0321618 C/m²
        let s = titration_charge_density(1000.0, 2.5e-6, 4e-4).unwrap();
        assert_relative_eq!(s, 0.032_161_8, max_relative = 1e-5);
    }

    #[test]
    fn grahame_inverts_and_linearises() {
        let t = kelvin(20.0);
        let eps = permittivity(t).unwrap();
        let c = 100.0;
        let psi = grahame_potential(0.03, eps, t, c).unwrap();
        let back = (8.0 * VACUUM_PERMITTIVITY * eps * BOLTZMANN * t * c * AVOGADRO).sqrt()
            * (ELEMENTARY_CHARGE * psi / (2.0 * BOLTZMANN * t)).sinh();
        assert_relative_eq!(back, 0.03, max_relative = 1e-12);
        // small charge: Gouy–Chapman linear limit σ = ε0 εr κ ψ
        let kappa = 1.0 / debye_length(eps, t, c).unwrap();
        let small = grahame_potential(1e-6, eps, t, c).unwrap();
        assert_relative_eq!(
            1e-6 / (VACUUM_PERMITTIVITY * eps * kappa),
            small,
            max_relative = 1e-6
        );
        // sign follows the charge
        assert!(grahame_potential(-0.03, eps, t, c).unwrap() < 0.0);
    }

    #[test]
    fn bad_input_names_parameter() {
        assert!(
            debye_length(80.0, 293.0, 0.0)
                .unwrap_err()
                .to_string()
                .contains("salt")
        );
        assert!(
            titration_charge_density(1000.0, 0.0, 4e-4)
                .unwrap_err()
                .to_string()
                .contains("radius")
        );
    }
}
