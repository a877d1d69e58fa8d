//! Squeeze-film lubrication, normal and pair-wise, SPEC §2.6:
//! F = 6π η R² v / D with R the Derjaguin radius (two spheres a1a2/(a1+a2), so
//! 3/2 π η a² v/D for equal spheres; sphere–wall a), v = −dD/dt the approach speed.
//! The coefficient is held at its D_lub,min value below the minimum gap and is zero
//! beyond the range.
//!
//! This is a damper, not a [`super::SurfaceForce`]: it depends on the relative normal
//! velocity. It acts equally and oppositely on the two bodies (pairwise symmetric, so it
//! conserves momentum) and resists approach and separation alike. It is the stiff term of
//! the whole model (SPEC §1.5): explicitly it limits the step to Δt < m*/c, so the
//! integrator treats it implicitly using [`Lubrication::coefficient`].

use std::f64::consts::PI;

use super::PairGeometry;
use crate::error::{Check, Error, Result};

/// Squeeze-film damper of a pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lubrication {
    /// 6π η R², N s.
    strength: f64,
    /// 1/(6π η R²), 1/(N s).
    inv_strength: f64,
    min_gap: f64,
    range: f64,
}

impl Lubrication {
    /// `viscosity` η (> 0 Pa s), `min_gap` D_lub,min (> 0 m), `range` beyond which the
    /// damper is off (> min_gap, m).
    pub fn new(viscosity: f64, geometry: PairGeometry, min_gap: f64, range: f64) -> Result<Self> {
        let eta = Check::new("viscosity", "Pa s", viscosity).positive()?;
        let min_gap = Check::new("lubrication minimum gap", "m", min_gap).positive()?;
        let range = Check::new("lubrication range", "m", range).positive()?;
        if range <= min_gap {
            return Err(Error::OutOfRange {
                parameter: "lubrication range".into(),
                unit: "m",
                value: range,
                valid: format!("> the minimum gap ({min_gap:e} m)"),
            });
        }
        let r = geometry.effective_radius();
        let strength = 6.0 * PI * eta * r * r;
        Ok(Self {
            strength,
            inv_strength: 1.0 / strength,
            min_gap,
            range,
        })
    }

    /// Damping coefficient c(D) = 6π η R²/max(D, D_lub,min) for D ≤ range, else 0 (N s/m).
    pub fn coefficient(&self, d: f64) -> f64 {
        if d > self.range {
            0.0
        } else {
            self.strength / d.max(self.min_gap)
        }
    }

    /// [`Self::coefficient`] c(D) and 1/c(D) (s/N·m) for D ≤ range, from one division:
    /// c = 6π η R² · 1/max(D, D_lub,min), 1/c = max(D, D_lub,min)/(6π η R²).
    #[inline(always)]
    pub fn coefficient_and_inverse(&self, d: f64) -> (f64, f64) {
        let gap = d.max(self.min_gap);
        (self.strength * (1.0 / gap), gap * self.inv_strength)
    }

    /// Normal force c(D)·v (N, positive = repulsive) at approach speed `approach_speed`
    /// v = −dD/dt (m/s): repulsive while approaching, attractive while separating.
    pub fn force(&self, d: f64, approach_speed: f64) -> f64 {
        self.coefficient(d) * approach_speed
    }

    /// The minimum gap D_lub,min, m.
    pub fn min_gap(&self) -> f64 {
        self.min_gap
    }

    /// The range beyond which the damper is off, m.
    pub fn range(&self) -> f64 {
        self.range
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn pp(a1: f64, a2: f64) -> PairGeometry {
        PairGeometry::sphere_sphere(a1, a2).unwrap()
    }

    #[test]
    fn hand_values() {
        // Equal spheres a = 2.1 µm, η = 1 mPa s, D = 10 nm:
        // 3/2 π η a²/D = 1.5π·1e-3·4.41e-12/1e-8 = 2.0781635403e-6 N s/m.
        let l = Lubrication::new(1e-3, pp(2.1e-6, 2.1e-6), 1e-9, 1.05e-6).unwrap();
        assert_relative_eq!(l.coefficient(1e-8), 2.078_163_540_3e-6, max_relative = 1e-9);
        // Wall, same sphere: 6π η a²/D is four times that.
        let w = Lubrication::new(
            1e-3,
            PairGeometry::sphere_plate(2.1e-6).unwrap(),
            1e-9,
            1.05e-6,
        )
        .unwrap();
        assert_relative_eq!(
            w.coefficient(1e-8),
            4.0 * 2.078_163_540_3e-6,
            max_relative = 1e-9
        );
        // Approaching at 1 mm/s: repulsive; separating: attractive, equal magnitude.
        assert_relative_eq!(l.force(1e-8, 1e-3), 2.078_163_540_3e-9, max_relative = 1e-9);
        assert_eq!(l.force(1e-8, -1e-3), -l.force(1e-8, 1e-3));
    }

    /// The pair of one division is c(D) and 1/c(D) to rounding (2 ulp), held below the
    /// minimum gap like c.
    #[test]
    fn coefficient_and_inverse_are_c_and_its_reciprocal() {
        let l = Lubrication::new(1e-3, pp(2.1e-6, 2.1e-6), 1e-9, 1.05e-6).unwrap();
        for d in [-2e-9, 0.5e-9, 1e-9, 3.7e-9, 1e-8, 4.2e-7, 1.05e-6] {
            let (c, inv_c) = l.coefficient_and_inverse(d);
            assert_relative_eq!(c, l.coefficient(d), max_relative = 4.5e-16);
            assert_relative_eq!(c * inv_c, 1.0, max_relative = 4.5e-16);
        }
        assert_eq!(
            l.coefficient_and_inverse(-2e-9),
            l.coefficient_and_inverse(1e-9)
        );
    }

    #[test]
    fn held_below_min_gap_and_off_beyond_range() {
        let l = Lubrication::new(1e-3, pp(1e-6, 2e-6), 1e-9, 5e-7).unwrap();
        let c_min = l.coefficient(l.min_gap());
        assert_eq!(l.coefficient(0.5e-9), c_min);
        assert_eq!(l.coefficient(-3e-9), c_min);
        assert_relative_eq!(l.coefficient(2e-9), 0.5 * c_min, max_relative = 1e-14);
        assert!(l.coefficient(l.range()) > 0.0);
        assert_eq!(l.coefficient(5.0001e-7), 0.0);
    }

    #[test]
    fn symmetric_in_the_order_of_the_spheres() {
        let l12 = Lubrication::new(1e-3, pp(1e-6, 2e-6), 1e-9, 5e-7).unwrap();
        let l21 = Lubrication::new(1e-3, pp(2e-6, 1e-6), 1e-9, 5e-7).unwrap();
        assert_eq!(l12.coefficient(3e-9), l21.coefficient(3e-9));
    }

    #[test]
    fn invalid_inputs_name_the_parameter() {
        let g = pp(1e-6, 1e-6);
        let msg = Lubrication::new(0.0, g, 1e-9, 1e-7)
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("viscosity") && msg.contains("> 0 Pa s"),
            "{msg}"
        );
        let msg = Lubrication::new(1e-3, g, 0.0, 1e-7)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("lubrication minimum gap"), "{msg}");
        let msg = Lubrication::new(1e-3, g, 1e-8, 1e-8)
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("lubrication range") && msg.contains("minimum gap (1e-8 m)"),
            "{msg}"
        );
    }
}
