//! Lewis acid–base (polar, "hydrophobic") interaction of van Oss, SPEC §2.4.
//!
//! Free energy of adhesion per unit area of solids 1 and 2 across medium 3:
//! ΔG_AB(132) = 2 [√γ3⁺ (√γ1⁻ + √γ2⁻ − √γ3⁻) + √γ3⁻ (√γ1⁺ + √γ2⁺ − √γ3⁺) − √(γ1⁺γ2⁻) − √(γ1⁻γ2⁺)],
//! and, in the Derjaguin approximation with decay length λ and closest approach D0,
//! W = 2π R λ ΔG_AB exp((D0 − D)/λ) with R the Derjaguin radius (two spheres
//! a1a2/(a1+a2), so π a λ ΔG for equal spheres; sphere–plate a), F = −dW/dD = W/λ.
//! ΔG < 0 attracts.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use super::{PairGeometry, SurfaceForce};
use crate::error::{Check, Result};

/// Van Oss surface-tension components of a surface, J/m² (each ≥ 0).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceTension {
    /// Lifshitz–van der Waals (apolar) component γ^LW, J/m².
    pub lw: f64,
    /// Electron-acceptor (acid) component γ⁺, J/m².
    pub plus: f64,
    /// Electron-donor (base) component γ⁻, J/m².
    pub minus: f64,
}

impl SurfaceTension {
    /// Components given in mJ/m², as tables print them (no validation: these are library
    /// values; user input is checked where the material is validated).
    pub const fn from_mj(lw: f64, plus: f64, minus: f64) -> Self {
        Self {
            lw: lw * 1e-3,
            plus: plus * 1e-3,
            minus: minus * 1e-3,
        }
    }
}

/// ΔG_AB(132) of solids `s1`, `s2` across `medium` (SPEC §2.4), J/m²; negative = attractive.
/// Components must be ≥ 0 (a negative one gives NaN).
pub fn delta_g_ab(s1: &SurfaceTension, s2: &SurfaceTension, medium: &SurfaceTension) -> f64 {
    let (p1, m1) = (s1.plus.sqrt(), s1.minus.sqrt());
    let (p2, m2) = (s2.plus.sqrt(), s2.minus.sqrt());
    let (p3, m3) = (medium.plus.sqrt(), medium.minus.sqrt());
    2.0 * (p3 * (m1 + m2 - m3) + m3 * (p1 + p2 - p3) - p1 * m2 - m1 * p2)
}

/// Acid–base interaction of a pair, exponentially decaying from the closest approach D0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AcidBase {
    /// W at D = D0, 2π R λ ΔG, J.
    amplitude: f64,
    decay_length: f64,
    d0: f64,
}

impl AcidBase {
    /// `delta_g` ΔG_AB (J/m², finite), `decay_length` λ (> 0 m), `d0` the closest
    /// approach D0 (≥ 0 m) at which W = 2π R λ ΔG.
    pub fn new(delta_g: f64, decay_length: f64, d0: f64, geometry: PairGeometry) -> Result<Self> {
        let delta_g = Check::new("acid-base free energy", "J/m^2", delta_g).finite()?;
        let decay_length = Check::new("acid-base decay length", "m", decay_length).positive()?;
        let d0 = Check::new("acid-base closest approach", "m", d0).non_negative()?;
        let amplitude = 2.0 * PI * geometry.effective_radius() * decay_length * delta_g;
        Ok(Self {
            amplitude,
            decay_length,
            d0,
        })
    }

    /// Energy at D = D0, J.
    pub fn amplitude(&self) -> f64 {
        self.amplitude
    }
}

impl SurfaceForce for AcidBase {
    fn energy(&self, d: f64) -> f64 {
        self.amplitude * ((self.d0 - d) / self.decay_length).exp()
    }

    fn force(&self, d: f64) -> f64 {
        self.energy(d) / self.decay_length
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const WATER: SurfaceTension = SurfaceTension::from_mj(21.8, 25.5, 25.5);

    fn pp(a1: f64, a2: f64) -> PairGeometry {
        PairGeometry::sphere_sphere(a1, a2).unwrap()
    }

    fn pw(a: f64) -> PairGeometry {
        PairGeometry::sphere_plate(a).unwrap()
    }

    #[test]
    fn delta_g_hand_values() {
        // Apolar solids (γ± = 0) in water (γ⁺ = γ⁻ = 25.5 mJ/m²):
        // 2[√25.5(0 − √25.5) + √25.5(0 − √25.5)] = −4·25.5 = −102 mJ/m², the classic value.
        let apolar = SurfaceTension::from_mj(40.0, 0.0, 0.0);
        assert_relative_eq!(
            delta_g_ab(&apolar, &apolar, &WATER),
            -0.102,
            max_relative = 1e-14
        );
        // APS (42, 0.57, 5.27) on PDMS (22.9, 0, 3.05) across the same water:
        // √25.5 = 5.0497525; 5.0497525·(2.2956481 + 1.7464249 − 5.0497525) = −5.0885320,
        // 5.0497525·(0.7549834 − 5.0497525) = −21.6875…, √(0.57·3.05) = 1.3185219, √(5.27·0) = 0
        // → 2·(−28.0945…) = −56.18915 mJ/m² (mpmath −56.189148797692). Tolerance 1e-13.
        let aps = SurfaceTension::from_mj(42.0, 0.57, 5.27);
        let pdms = SurfaceTension::from_mj(22.9, 0.0, 3.05);
        assert_relative_eq!(
            delta_g_ab(&aps, &pdms, &WATER),
            -0.056_189_148_797_692,
            max_relative = 1e-13
        );
        // Symmetric in the solids, and zero for solids identical to the medium.
        assert_relative_eq!(
            delta_g_ab(&pdms, &aps, &WATER),
            delta_g_ab(&aps, &pdms, &WATER),
            max_relative = 1e-15
        );
        assert!(delta_g_ab(&WATER, &WATER, &WATER).abs() < 1e-18);
    }

    #[test]
    fn energy_hand_values() {
        // Plate, a = 1 µm, λ = 0.6 nm, ΔG = −0.102 J/m², at D = D0:
        // W = 2π·1e-6·0.6e-9·(−0.102) = −3.8453094e-16 J; F = W/λ = −6.408849e-7 N.
        let l = AcidBase::new(-0.102, 0.6e-9, 0.158e-9, pw(1e-6)).unwrap();
        assert_relative_eq!(
            l.energy(0.158e-9),
            -3.845_309_408_0e-16,
            max_relative = 1e-10
        );
        assert_relative_eq!(l.force(0.158e-9), -6.408_849_013_3e-7, max_relative = 1e-10);
        // One decay length further out: e^{−1} of it.
        assert_relative_eq!(
            l.energy(0.758e-9),
            -3.845_309_408_0e-16 / std::f64::consts::E,
            max_relative = 1e-10
        );
        // Equal spheres: π a λ ΔG, half the plate value.
        let s = AcidBase::new(-0.102, 0.6e-9, 0.158e-9, pp(1e-6, 1e-6)).unwrap();
        assert_relative_eq!(s.amplitude(), 0.5 * l.amplitude(), max_relative = 1e-15);
    }

    #[test]
    fn force_is_minus_energy_gradient() {
        for g in [pp(1e-6, 2.5e-6), pw(2.1e-6)] {
            let l = AcidBase::new(-0.05, 0.6e-9, 0.158e-9, g).unwrap();
            for d in [0.2e-9, 1e-9, 5e-9] {
                let h = 1e-4 * d;
                let numeric = -(l.energy(d + h) - l.energy(d - h)) / (2.0 * h);
                assert_relative_eq!(l.force(d), numeric, max_relative = 1e-6);
            }
        }
    }

    #[test]
    fn symmetric_in_the_order_of_the_spheres() {
        let l12 = AcidBase::new(-0.05, 0.6e-9, 0.158e-9, pp(1e-6, 3e-6)).unwrap();
        let l21 = AcidBase::new(-0.05, 0.6e-9, 0.158e-9, pp(3e-6, 1e-6)).unwrap();
        assert_eq!(l12.energy(1e-9), l21.energy(1e-9));
        assert_eq!(l12.force(1e-9), l21.force(1e-9));
    }

    #[test]
    fn invalid_inputs_name_the_parameter() {
        let g = pw(1e-6);
        let msg = AcidBase::new(-0.05, 0.0, 0.158e-9, g)
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("acid-base decay length") && msg.contains("> 0 m"),
            "{msg}"
        );
        let msg = AcidBase::new(-0.05, 0.6e-9, -1e-10, g)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("acid-base closest approach"), "{msg}");
        // A negative component makes ΔG NaN, which the constructor refuses.
        let bad = SurfaceTension::from_mj(1.0, -1.0, 1.0);
        let msg = AcidBase::new(delta_g_ab(&bad, &bad, &WATER), 0.6e-9, 0.158e-9, g)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("acid-base free energy"), "{msg}");
    }
}
