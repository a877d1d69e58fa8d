//! Soft steric repulsion as a power law of the centre distance, SPEC §2.5:
//! W(r) = ε_s (σ/r)^n, F = −dW/dr = n W/r, with r = centre distance (sphere–sphere
//! D + a1 + a2, sphere–plate D + a). Since dr = dD, F is also −dW/dD.

use super::{PairGeometry, SurfaceForce};
use crate::error::{Check, Result};

/// Power-law steric repulsion of a pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Steric {
    strength: f64,
    sigma: f64,
    exponent: f64,
    geometry: PairGeometry,
}

impl Steric {
    /// `strength` ε_s (≥ 0 J), `sigma` σ (> 0 m), `exponent` n (> 0, sets the stiffness).
    pub fn new(strength: f64, sigma: f64, exponent: f64, geometry: PairGeometry) -> Result<Self> {
        let strength = Check::new("steric strength", "J", strength).non_negative()?;
        let sigma = Check::new("steric sigma", "m", sigma).positive()?;
        let exponent = Check::new("steric exponent", "1", exponent).positive()?;
        Ok(Self {
            strength,
            sigma,
            exponent,
            geometry,
        })
    }
}

impl SurfaceForce for Steric {
    fn energy(&self, d: f64) -> f64 {
        self.strength * (self.sigma / self.geometry.centre_distance(d)).powf(self.exponent)
    }

    fn force(&self, d: f64) -> f64 {
        self.exponent * self.energy(d) / self.geometry.centre_distance(d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn pp(a1: f64, a2: f64) -> PairGeometry {
        PairGeometry::sphere_sphere(a1, a2).unwrap()
    }

    fn pw(a: f64) -> PairGeometry {
        PairGeometry::sphere_plate(a).unwrap()
    }

    #[test]
    fn hand_values() {
        // Spheres a1 = a2 = 1 µm, σ = 2.01 µm, n = 12, ε_s = 1e-20 J, D = 0.01 µm:
        // r = 2.01 µm = σ, so W = ε_s = 1e-20 J and F = 12·1e-20/2.01e-6 = 5.970149e-14 N.
        let l = Steric::new(1e-20, 2.01e-6, 12.0, pp(1e-6, 1e-6)).unwrap();
        assert_relative_eq!(l.energy(1e-8), 1e-20, max_relative = 1e-14);
        assert_relative_eq!(l.force(1e-8), 12e-20 / 2.01e-6, max_relative = 1e-14);
        // Plate, a = 1 µm, σ = 1 µm, n = 2, D = 1 µm: r = 2 µm, W = ε_s/4 = 2.5e-21 J,
        // F = 2(ε_s/4)/2e-6 = 2.5e-15 N.
        let l = Steric::new(1e-20, 1e-6, 2.0, pw(1e-6)).unwrap();
        assert_relative_eq!(l.energy(1e-6), 0.25e-20, max_relative = 1e-14);
        assert_relative_eq!(l.force(1e-6), 2.5e-15, max_relative = 1e-14);
    }

    #[test]
    fn force_is_minus_energy_gradient() {
        for g in [pp(1e-6, 3e-6), pw(2e-6)] {
            let l = Steric::new(1e-19, 2e-6, 9.5, g).unwrap();
            for d in [0.0, 1e-9, 1e-7, 2e-6] {
                let h = 1e-10;
                let numeric = -(l.energy(d + h) - l.energy(d - h)) / (2.0 * h);
                assert_relative_eq!(l.force(d), numeric, max_relative = 1e-6);
            }
        }
    }

    #[test]
    fn symmetric_in_the_order_of_the_spheres() {
        let l12 = Steric::new(1e-19, 2e-6, 9.5, pp(1e-6, 3e-6)).unwrap();
        let l21 = Steric::new(1e-19, 2e-6, 9.5, pp(3e-6, 1e-6)).unwrap();
        assert_eq!(l12.force(1e-8), l21.force(1e-8));
    }

    #[test]
    fn invalid_inputs_name_the_parameter() {
        let g = pw(1e-6);
        let msg = Steric::new(1e-20, 1e-6, 0.0, g).unwrap_err().to_string();
        assert!(
            msg.contains("steric exponent") && msg.contains("> 0"),
            "{msg}"
        );
        let msg = Steric::new(1e-20, -1e-6, 12.0, g).unwrap_err().to_string();
        assert!(
            msg.contains("steric sigma") && msg.contains("> 0 m"),
            "{msg}"
        );
        let msg = Steric::new(-1e-20, 1e-6, 12.0, g).unwrap_err().to_string();
        assert!(
            msg.contains("steric strength") && msg.contains(">= 0 J"),
            "{msg}"
        );
    }
}
