//! Primitive walls: plane and sphere (analytic), box and square pillar (parry `Cuboid`),
//! finite cylinder (parry `Cylinder`). Each answers one [`WallContact`] per query, computed in
//! coordinates local to the shape.
//!
//! A centre exactly on the surface (zero distance) has no centre-to-surface direction; the
//! normal then is the inward normal of the face it lies on (on an edge, of the face it lies
//! on most nearly).

use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{Cuboid, Cylinder};

use super::{WallContact, from_parry, to_parry};
use crate::Vec3;
use crate::error::{Check, Error, Result};

/// Requires every component of `v` (parameter `{name}.{what}`, in m) to be finite.
pub(super) fn finite_vec(name: &str, what: &str, v: &Vec3) -> Result<()> {
    for (i, x) in v.iter().enumerate() {
        Check::new(&format!("{name}.{what}[{i}]"), "m", *x).finite()?;
    }
    Ok(())
}

/// `v` normalised; refuses a zero or non-finite vector (parameter `{name}.{what}`).
fn unit_vec(name: &str, what: &str, v: &Vec3) -> Result<Vec3> {
    for (i, x) in v.iter().enumerate() {
        Check::new(&format!("{name}.{what}[{i}]"), "1", *x).finite()?;
    }
    let norm = v.norm();
    if norm > 0.0 && norm.is_finite() {
        Ok(v / norm)
    } else {
        Err(Error::Invalid {
            parameter: format!("{name}.{what}"),
            reason: format!(
                "must be a non-zero direction (it is normalised), got [{}, {}, {}]",
                v.x, v.y, v.z
            ),
        })
    }
}

/// An infinite plane; the solid is the half-space behind `normal`.
#[derive(Clone, Debug)]
pub(super) struct PlaneWall {
    point: Vec3,
    /// Unit normal into the fluid.
    normal: Vec3,
}

impl PlaneWall {
    /// A plane through `point` with (normalised) `normal` into the fluid.
    pub(super) fn new(name: &str, point: &Vec3, normal: &Vec3) -> Result<Self> {
        finite_vec(name, "point", point)?;
        Ok(Self {
            point: *point,
            normal: unit_vec(name, "normal", normal)?,
        })
    }

    /// The contact of a centre `c`.
    pub(super) fn contact(&self, c: &Vec3) -> WallContact {
        let distance = (c - self.point).dot(&self.normal);
        WallContact {
            distance,
            normal: -self.normal,
            point: c - distance * self.normal,
        }
    }

    /// The half-space's box: bounded only on the fluid side of an axis-aligned normal.
    pub(super) fn aabb(&self) -> (Vec3, Vec3) {
        let mut lo = Vec3::repeat(f64::NEG_INFINITY);
        let mut hi = Vec3::repeat(f64::INFINITY);
        for k in 0..3 {
            if self.normal[(k + 1) % 3] == 0.0 && self.normal[(k + 2) % 3] == 0.0 {
                if self.normal[k] > 0.0 {
                    hi[k] = self.point[k];
                } else {
                    lo[k] = self.point[k];
                }
            }
        }
        (lo, hi)
    }

    /// Whether `p` is behind the plane or on it.
    pub(super) fn contains(&self, p: &Vec3) -> bool {
        (p - self.point).dot(&self.normal) <= 0.0
    }
}

/// A solid axis-aligned box (also the square pillar).
#[derive(Clone, Debug)]
pub(super) struct BoxWall {
    centre: Vec3,
    cuboid: Cuboid,
}

impl BoxWall {
    /// The box `[lo, hi]`.
    pub(super) fn new(name: &str, lo: &Vec3, hi: &Vec3) -> Result<Self> {
        finite_vec(name, "lo", lo)?;
        finite_vec(name, "hi", hi)?;
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            Check::new(&format!("{name}.hi.{axis} - lo.{axis}"), "m", hi[k] - lo[k]).positive()?;
        }
        let half = (hi - lo) / 2.0;
        Ok(Self {
            centre: (lo + hi) / 2.0,
            cuboid: Cuboid::new(to_parry(&half)),
        })
    }

    /// The pillar along `axis` with cross-section centre and half widths in the two other
    /// coordinates (increasing order), spanning `[from, to]`.
    pub(super) fn pillar(
        name: &str,
        axis: usize,
        centre: [f64; 2],
        half_width: [f64; 2],
        from: f64,
        to: f64,
    ) -> Result<Self> {
        if axis > 2 {
            return Err(Error::Invalid {
                parameter: format!("{name}.axis"),
                reason: format!("must be 0 (x), 1 (y) or 2 (z), got {axis}"),
            });
        }
        let mut lo = Vec3::zeros();
        let mut hi = Vec3::zeros();
        let across = [(axis + 1) % 3, (axis + 2) % 3];
        let across = [across[0].min(across[1]), across[0].max(across[1])];
        for (i, &k) in across.iter().enumerate() {
            let c = Check::new(&format!("{name}.centre[{i}]"), "m", centre[i]).finite()?;
            let h =
                Check::new(&format!("{name}.half_width[{i}]"), "m", half_width[i]).positive()?;
            lo[k] = c - h;
            hi[k] = c + h;
        }
        lo[axis] = Check::new(&format!("{name}.from"), "m", from).finite()?;
        hi[axis] = Check::new(&format!("{name}.to"), "m", to).finite()?;
        Check::new(&format!("{name}.to - from"), "m", to - from).positive()?;
        Self::new(name, &lo, &hi)
    }

    /// The contact of a centre `c`.
    pub(super) fn contact(&self, c: &Vec3) -> WallContact {
        let p = to_parry(&(c - self.centre));
        let proj = self.cuboid.project_local_point(p, false);
        let diff = from_parry(proj.point - p);
        let d = diff.norm();
        let (distance, normal) = if d == 0.0 {
            let h = self.cuboid.half_extents;
            let excess = [p.x.abs() - h.x, p.y.abs() - h.y, p.z.abs() - h.z];
            let k = (0..3).fold(0, |best, k| if excess[k] > excess[best] { k } else { best });
            let mut inward = Vec3::zeros();
            inward[k] = -p[k].signum();
            (0.0, inward)
        } else if proj.is_inside {
            (-d, -diff / d)
        } else {
            (d, diff / d)
        };
        WallContact {
            distance,
            normal,
            point: c + diff,
        }
    }

    /// The box itself.
    pub(super) fn aabb(&self) -> (Vec3, Vec3) {
        let half = from_parry(self.cuboid.half_extents);
        (self.centre - half, self.centre + half)
    }

    /// Whether `p` is inside the box or on its surface.
    pub(super) fn contains(&self, p: &Vec3) -> bool {
        self.cuboid
            .contains_local_point(to_parry(&(p - self.centre)))
    }
}

/// A solid finite cylinder; parry's `Cylinder` is along local y, centred at the origin.
#[derive(Clone, Debug)]
pub(super) struct CylinderWall {
    /// Mid-point of the axis.
    mid: Vec3,
    /// Local frame: x, y (the axis) and z directions.
    frame: [Vec3; 3],
    cylinder: Cylinder,
}

impl CylinderWall {
    /// The cylinder over the base disc at `base` along (normalised) `axis`.
    pub(super) fn new(
        name: &str,
        base: &Vec3,
        axis: &Vec3,
        radius: f64,
        height: f64,
    ) -> Result<Self> {
        finite_vec(name, "base", base)?;
        let a = unit_vec(name, "axis", axis)?;
        let radius = Check::new(&format!("{name}.radius"), "m", radius).positive()?;
        let height = Check::new(&format!("{name}.height"), "m", height).positive()?;
        // The coordinate axis least aligned with `a` gives a well-conditioned first direction.
        let k = (0..3).fold(
            0,
            |best, k| if a[k].abs() < a[best].abs() { k } else { best },
        );
        let u = a.cross(&Vec3::ith(k, 1.0)).normalize();
        let w = u.cross(&a);
        Ok(Self {
            mid: base + a * (height / 2.0),
            frame: [u, a, w],
            cylinder: Cylinder::new(height / 2.0, radius),
        })
    }

    /// World vector `v` in the local frame.
    fn to_local(&self, v: &Vec3) -> parry3d_f64::math::Vector {
        let [u, a, w] = &self.frame;
        parry3d_f64::math::Vector::new(u.dot(v), a.dot(v), w.dot(v))
    }

    /// Local vector `v` in world coordinates.
    fn to_world(&self, v: parry3d_f64::math::Vector) -> Vec3 {
        let [u, a, w] = &self.frame;
        u * v.x + a * v.y + w * v.z
    }

    /// The contact of a centre `c`.
    pub(super) fn contact(&self, c: &Vec3) -> WallContact {
        let p = self.to_local(&(c - self.mid));
        let proj = self.cylinder.project_local_point(p, false);
        let diff = self.to_world(proj.point - p);
        let d = diff.norm();
        let (distance, normal) = if d == 0.0 {
            let rho = p.x.hypot(p.z);
            let radial_excess = rho - self.cylinder.radius;
            let axial_excess = p.y.abs() - self.cylinder.half_height;
            let outward = if axial_excess >= radial_excess {
                self.frame[1] * p.y.signum()
            } else {
                (self.frame[0] * p.x + self.frame[2] * p.z) / rho
            };
            (0.0, -outward)
        } else if proj.is_inside {
            (-d, -diff / d)
        } else {
            (d, diff / d)
        };
        WallContact {
            distance,
            normal,
            point: c + diff,
        }
    }

    /// The exact box of the cylinder.
    pub(super) fn aabb(&self) -> (Vec3, Vec3) {
        let a = &self.frame[1];
        let ext = a.map(|ak| {
            self.cylinder.half_height * ak.abs()
                + self.cylinder.radius * (1.0 - ak * ak).max(0.0).sqrt()
        });
        (self.mid - ext, self.mid + ext)
    }

    /// Whether `p` is inside the cylinder or on its surface.
    pub(super) fn contains(&self, p: &Vec3) -> bool {
        self.cylinder
            .contains_local_point(self.to_local(&(p - self.mid)))
    }
}

/// A solid sphere (e.g. the collector of Happel's cell, `crate::flow::happel`): the
/// distance of a centre c is |c − o| − R, the normal points from c towards o.
#[derive(Clone, Debug)]
pub(super) struct SphereWall {
    centre: Vec3,
    radius: f64,
}

impl SphereWall {
    /// The sphere of `radius` (m, > 0) about `centre`.
    pub(super) fn new(name: &str, centre: &Vec3, radius: f64) -> Result<Self> {
        finite_vec(name, "centre", centre)?;
        let radius = Check::new(&format!("{name}.radius"), "m", radius).positive()?;
        Ok(Self {
            centre: *centre,
            radius,
        })
    }

    /// The contact of a centre `c`; at the sphere's own centre the normal is −z.
    pub(super) fn contact(&self, c: &Vec3) -> WallContact {
        let d = self.centre - c;
        let r = d.norm();
        let normal = if r > 0.0 { d / r } else { -Vec3::z() };
        WallContact {
            distance: r - self.radius,
            normal,
            point: self.centre - normal * self.radius,
        }
    }

    /// The sphere's box.
    pub(super) fn aabb(&self) -> (Vec3, Vec3) {
        let h = Vec3::repeat(self.radius);
        (self.centre - h, self.centre + h)
    }

    /// Whether `p` is inside the sphere or on its surface.
    pub(super) fn contains(&self, p: &Vec3) -> bool {
        (p - self.centre).norm() <= self.radius
    }
}
