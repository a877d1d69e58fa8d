//! Non-retarded Hamaker constant from Lifshitz theory (SPEC §2.2):
//! A_132 ≈ ¾ kT (ε1−ε3)/(ε1+ε3) · (ε2−ε3)/(ε2+ε3)
//!       + 3hν_e/(8√2) · (n1²−n3²)(n2²−n3²) / [√(n1²+n3²) √(n2²+n3²) (√(n1²+n3²) + √(n2²+n3²))],
//! materials 1 and 2 across medium 3, ν_e the mean of the three absorption frequencies.

use serde::{Deserialize, Serialize};

use super::water::Water;
use crate::error::{Check, Result};
use crate::units::{BOLTZMANN, PLANCK, T_REF_OPTICS};

/// Dielectric and optical data of a solid (SPEC §4).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Optical {
    /// Main UV absorption frequency ν_e, Hz.
    pub absorption_frequency: f64,
    /// Static relative permittivity (taken temperature independent).
    pub permittivity: f64,
    /// Refractive index at 20 °C.
    pub refractive_index: f64,
    /// Thermo-optic coefficient dn/dT, 1/K.
    pub dn_dt: f64,
}

impl Optical {
    /// Refractive index at `temperature` (K): n(T) = n(T0) + (dn/dT)(T − T0), T0 = 293.15 K.
    pub fn refractive_index_at(&self, temperature: f64) -> f64 {
        self.refractive_index + self.dn_dt * (temperature - T_REF_OPTICS)
    }

    /// Checks every field.
    pub fn validated(self, material: &str) -> Result<Self> {
        Check::new(
            &format!("{material}.absorption_frequency"),
            "Hz",
            self.absorption_frequency,
        )
        .positive()?;
        Check::new(&format!("{material}.permittivity"), "1", self.permittivity).positive()?;
        Check::new(
            &format!("{material}.refractive_index"),
            "1",
            self.refractive_index,
        )
        .positive()?;
        Check::new(&format!("{material}.dn_dt"), "1/K", self.dn_dt).finite()?;
        Ok(self)
    }
}

/// Lifshitz Hamaker constant (J) of solids 1 and 2 across `medium` at the medium's
/// temperature; positive = attractive van der Waals.
pub fn lifshitz_hamaker(m1: &Optical, m2: &Optical, medium: &Water) -> f64 {
    let t = medium.temperature;
    let (e1, e2, e3) = (m1.permittivity, m2.permittivity, medium.permittivity);
    let zero_frequency = 0.75 * BOLTZMANN * t * (e1 - e3) / (e1 + e3) * (e2 - e3) / (e2 + e3);
    let n1 = m1.refractive_index_at(t).powi(2);
    let n2 = m2.refractive_index_at(t).powi(2);
    let n3 = medium.refractive_index.powi(2);
    let nu_e =
        (m1.absorption_frequency + m2.absorption_frequency + medium.absorption_frequency) / 3.0;
    let (s1, s2) = ((n1 + n3).sqrt(), (n2 + n3).sqrt());
    let dispersion =
        3.0 * PLANCK * nu_e / (8.0 * 2f64.sqrt()) * (n1 - n3) * (n2 - n3) / (s1 * s2 * (s1 + s2));
    zero_frequency + dispersion
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::kelvin;
    use approx::assert_relative_eq;

    fn ps() -> Optical {
        Optical {
            absorption_frequency: 2.3e15,
            permittivity: 2.55,
            refractive_index: 1.557,
            dn_dt: -1.42e-4,
        }
    }

    #[test]
    fn identical_materials_reduce_to_israelachvili_form() {
        // For 1 = 2 the expression is ¾kT((ε1−ε3)/(ε1+ε3))² + 3hν_e/(16√2) (n1²−n3²)²/(n1²+n3²)^{3/2}.
        let w = Water::new(kelvin(20.0), 100.0).unwrap();
        let a = lifshitz_hamaker(&ps(), &ps(), &w);
        let (e1, e3) = (2.55, w.permittivity);
        let (n1, n3) = (1.557f64.powi(2), w.refractive_index.powi(2));
        let nu = (2.3e15 * 2.0 + 3.0e15) / 3.0;
        let expected = 0.75 * BOLTZMANN * w.temperature * ((e1 - e3) / (e1 + e3)).powi(2)
            + 3.0 * PLANCK * nu / (16.0 * 2f64.sqrt()) * (n1 - n3).powi(2) / (n1 + n3).powf(1.5);
        assert_relative_eq!(a, expected, max_relative = 1e-12);
        // hand value with n3 = 1.33299, ε3 = 80.0886 at 20 °C: 2.67e-21 J static +
        // 3·6.626e-34·2.533e15/(16√2)·0.6474²/4.2014^1.5 = 1.08e-20 J dispersion → 1.35e-20 J
        // (the study quotes 1.4e-20 J for PS–PS)
        assert_relative_eq!(a, 1.35e-20, max_relative = 1e-2);
    }

    #[test]
    fn symmetric_and_sign_changes_across_medium() {
        let w = Water::new(kelvin(20.0), 10.0).unwrap();
        let pdms = Optical {
            absorption_frequency: 2.8e15,
            permittivity: 2.75,
            refractive_index: 1.41,
            dn_dt: -4.5e-4,
        };
        assert_relative_eq!(
            lifshitz_hamaker(&ps(), &pdms, &w),
            lifshitz_hamaker(&pdms, &ps(), &w),
            max_relative = 1e-14
        );
        // a material optically matched to water has a vanishing dispersion part
        let matched = Optical {
            absorption_frequency: 3.0e15,
            permittivity: w.permittivity,
            refractive_index: w.refractive_index,
            dn_dt: 0.0,
        };
        assert!(lifshitz_hamaker(&ps(), &matched, &w).abs() < 1e-30);
    }

    #[test]
    fn thermo_optic_shift() {
        let p = ps();
        assert_relative_eq!(
            p.refractive_index_at(kelvin(80.0)),
            1.557 - 1.42e-4 * 60.0,
            max_relative = 1e-12
        );
    }
}
