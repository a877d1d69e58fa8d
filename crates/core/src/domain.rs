//! The simulation box: bounds and periodic axes, minimum-image separation and wrapping.

use serde::{Deserialize, Serialize};

use crate::Vec3;
use crate::error::{Error, Result};

/// An axis-aligned box, periodic or not along each axis.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    /// Lower corner, m.
    pub lo: Vec3,
    /// Upper corner, m.
    pub hi: Vec3,
    /// Periodic axes (x, y, z).
    pub periodic: [bool; 3],
}

impl Domain {
    /// A checked domain: hi > lo on every axis, all finite.
    pub fn new(lo: Vec3, hi: Vec3, periodic: [bool; 3]) -> Result<Self> {
        for k in 0..3 {
            if !(lo[k].is_finite() && hi[k].is_finite() && hi[k] > lo[k]) {
                return Err(Error::Invalid {
                    parameter: "domain".into(),
                    reason: format!(
                        "axis {k}: need finite lo < hi (m), got lo = {:e}, hi = {:e}",
                        lo[k], hi[k]
                    ),
                });
            }
        }
        Ok(Self { lo, hi, periodic })
    }

    /// Edge lengths, m.
    pub fn lengths(&self) -> Vec3 {
        self.hi - self.lo
    }

    /// The separation vector `d` reduced to its nearest periodic image. Separations of
    /// wrapped positions lie within one box length, so one compare-and-shift does it
    /// (`f64::round` is a libm call on baseline x86-64 and cost 20 % of the pair loop);
    /// anything farther falls back to rounding.
    #[inline]
    pub fn minimum_image(&self, mut d: Vec3) -> Vec3 {
        for k in 0..3 {
            if self.periodic[k] {
                let l = self.hi[k] - self.lo[k];
                let h = 0.5 * l;
                if d[k] > h {
                    d[k] -= l;
                } else if d[k] < -h {
                    d[k] += l;
                }
                if d[k].abs() > h {
                    d[k] -= l * (d[k] / l).round();
                }
            }
        }
        d
    }

    /// Maps a position back into the box along periodic axes.
    #[inline]
    pub fn wrap(&self, x: &mut Vec3) {
        let l = self.lengths();
        for k in 0..3 {
            if self.periodic[k] {
                x[k] = self.lo[k] + (x[k] - self.lo[k]).rem_euclid(l[k]);
            }
        }
    }

    /// Whether `x` lies inside the box (bounds inclusive).
    pub fn contains(&self, x: &Vec3) -> bool {
        (0..3).all(|k| x[k] >= self.lo[k] && x[k] <= self.hi[k])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(periodic: [bool; 3]) -> Domain {
        Domain::new(Vec3::zeros(), Vec3::new(1.0, 2.0, 4.0), periodic).unwrap()
    }

    #[test]
    fn minimum_image_only_on_periodic_axes() {
        let d = unit([true, false, true]);
        let r = d.minimum_image(Vec3::new(0.9, 1.9, -3.0));
        assert!((r - Vec3::new(-0.1, 1.9, 1.0)).norm() < 1e-15);
    }

    #[test]
    fn minimum_image_of_far_separations() {
        let d = unit([true, true, true]);
        // several box lengths away: same image as rounding
        let r = d.minimum_image(Vec3::new(3.3, -5.1, 9.5));
        assert!((r - Vec3::new(0.3, 0.9, 1.5)).norm() < 1e-12, "{r}");
        for x in [-0.49, 0.49, 0.51, -0.51, 0.99, -0.99] {
            assert!(d.minimum_image(Vec3::new(x, 0.0, 0.0)).x.abs() <= 0.5);
        }
    }

    #[test]
    fn wrap_into_box() {
        let d = unit([true, true, false]);
        let mut x = Vec3::new(-0.25, 4.5, 7.0);
        d.wrap(&mut x);
        assert!((x - Vec3::new(0.75, 0.5, 7.0)).norm() < 1e-15);
        assert!(!d.contains(&x));
    }

    #[test]
    fn degenerate_box_is_refused() {
        let e = Domain::new(Vec3::zeros(), Vec3::new(1.0, 0.0, 1.0), [false; 3]).unwrap_err();
        assert!(e.to_string().contains("domain"));
    }
}
