//! Colloidal surface forces (SPEC §2): van der Waals, electric double layer, Lewis
//! acid–base, steric and lubrication, their clamped and scaled sum, and the tabulated
//! form the DEM pair loop evaluates.
//!
//! Conventions: `d` = D is the surface-to-surface separation (m), a force F(D) is the
//! normal force with positive = repulsive, and F = −dW/dD.

pub mod acid_base;
pub mod edl;
pub mod lubrication;
pub mod patchy;
pub mod rough;
pub mod sei;
pub mod steric;
pub mod table;
pub mod vdw;

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::error::{Check, Error, Result};

pub use acid_base::{AcidBase, SurfaceTension, delta_g_ab};
pub use edl::DoubleLayer;
pub use lubrication::Lubrication;
pub use steric::Steric;
pub use table::ForceTable;
pub use vdw::{HamakerForm, VanDerWaals};

/// The two bodies of a pair: two spheres, or a sphere and a flat plate (a wall of
/// infinite radius).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum PairGeometry {
    /// Two spheres of radii `a1`, `a2` (m).
    SphereSphere {
        /// Radius of the first sphere, m.
        a1: f64,
        /// Radius of the second sphere, m.
        a2: f64,
    },
    /// A sphere of radius `a` (m) and a plate.
    SpherePlate {
        /// Radius of the sphere, m.
        a: f64,
    },
}

impl PairGeometry {
    /// Two spheres; both radii must be > 0 m.
    pub fn sphere_sphere(a1: f64, a2: f64) -> Result<Self> {
        let a1 = Check::new("radius", "m", a1).positive()?;
        let a2 = Check::new("radius of the second particle", "m", a2).positive()?;
        Ok(Self::SphereSphere { a1, a2 })
    }

    /// A sphere and a plate; the radius must be > 0 m.
    pub fn sphere_plate(a: f64) -> Result<Self> {
        let a = Check::new("radius", "m", a).positive()?;
        Ok(Self::SpherePlate { a })
    }

    /// Derjaguin radius R (m): a1 a2/(a1 + a2) for two spheres (a/2 for equal ones),
    /// a for a sphere and a plate.
    pub fn effective_radius(&self) -> f64 {
        match *self {
            Self::SphereSphere { a1, a2 } => a1 * a2 / (a1 + a2),
            Self::SpherePlate { a } => a,
        }
    }

    /// Centre distance (m) at separation `d`: D + a1 + a2 for two spheres, and the
    /// centre-to-plate distance D + a for a sphere and a plate.
    pub fn centre_distance(&self, d: f64) -> f64 {
        match *self {
            Self::SphereSphere { a1, a2 } => d + a1 + a2,
            Self::SpherePlate { a } => d + a,
        }
    }
}

/// A surface-force law in its exact (unclamped) form: energy W(D) (J) and normal force
/// F(D) = −dW/dD (N, positive = repulsive) at separation D (m).
pub trait SurfaceForce: Send + Sync {
    /// Interaction energy W(D), J.
    fn energy(&self, d: f64) -> f64;
    /// Normal force F(D) = −dW/dD, N, positive = repulsive.
    fn force(&self, d: f64) -> f64;
}

/// A family of surface forces (SPEC §2.1–2.5), switched on/off and scaled per pair kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    /// Van der Waals (Hamaker), SPEC §2.1.
    Vdw,
    /// Electric double layer (linear superposition), SPEC §2.3.
    Edl,
    /// Lewis acid–base (van Oss), SPEC §2.4.
    AcidBase,
    /// Steric power law, SPEC §2.5.
    Steric,
}

impl Family {
    /// Every family, in the order of SPEC §2.
    pub const ALL: [Family; 4] = [Family::Vdw, Family::Edl, Family::AcidBase, Family::Steric];

    /// Short name: "vdw", "edl", "ab", "steric".
    pub fn name(&self) -> &'static str {
        match self {
            Family::Vdw => "vdw",
            Family::Edl => "edl",
            Family::AcidBase => "ab",
            Family::Steric => "steric",
        }
    }
}

impl fmt::Display for Family {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Family {
    type Err = Error;

    /// Parses a short name ([`Family::name`]); an unknown name is an error listing the
    /// valid ones.
    fn from_str(s: &str) -> Result<Self> {
        Family::ALL
            .into_iter()
            .find(|f| f.name() == s)
            .ok_or_else(|| Error::Invalid {
                parameter: "interaction family".into(),
                reason: format!(
                    "unknown name {s:?}: valid names are {}",
                    Family::ALL.map(|f| f.name()).join(", ")
                ),
            })
    }
}

/// One scaled family of a [`Combined`] law.
struct Component {
    family: Family,
    law: Box<dyn SurfaceForce>,
    scale: f64,
}

impl Component {
    /// Scaled energy and force, held at D_min below it (see [`Combined`]).
    fn evaluate(&self, d_min: f64, d: f64) -> (f64, f64) {
        let (w, f) = if d < d_min {
            let f = self.law.force(d_min);
            (self.law.energy(d_min) + f * (d_min - d), f)
        } else {
            (self.law.energy(d), self.law.force(d))
        };
        (self.scale * w, self.scale * f)
    }
}

/// Sum of scaled families, each clamped below the closest approach D_min (SPEC §2): for
/// D < D_min (including overlap, D < 0) the force is held at F(D_min) and the energy
/// continues linearly, W(D) = W(D_min) + F(D_min)(D_min − D), so F = −dW/dD still holds.
///
/// With D_min = 0 the laws that diverge at contact (van der Waals) are infinite there;
/// the physical closest approach is 0.158–0.4 nm.
pub struct Combined {
    closest_approach: f64,
    components: Vec<Component>,
}

impl Combined {
    /// An empty sum (zero force) clamped below `closest_approach` D_min (≥ 0 m).
    pub fn new(closest_approach: f64) -> Result<Self> {
        let closest_approach =
            Check::new("closest approach", "m", closest_approach).non_negative()?;
        Ok(Self {
            closest_approach,
            components: Vec::new(),
        })
    }

    /// Adds `family` with its exact law, multiplied by `scale` (the per-pair-kind factor,
    /// e.g. 0.5 or 0.1). The scale must be finite; callers validate it with their
    /// parameter name (e.g. `Check::new("scale_pp", "1", s).finite()`). Adding a family
    /// that is already present replaces it.
    pub fn with(mut self, family: Family, law: Box<dyn SurfaceForce>, scale: f64) -> Self {
        debug_assert!(
            scale.is_finite(),
            "scale of {family} must be finite, got {scale}"
        );
        let component = Component { family, law, scale };
        match self.components.iter_mut().find(|c| c.family == family) {
            Some(existing) => *existing = component,
            None => self.components.push(component),
        }
        self
    }

    /// The closest approach D_min, m.
    pub fn closest_approach(&self) -> f64 {
        self.closest_approach
    }

    /// The families present, in the order they were added.
    pub fn families(&self) -> impl Iterator<Item = Family> + '_ {
        self.components.iter().map(|c| c.family)
    }

    /// The scale factor of `family`, if present.
    pub fn scale(&self, family: Family) -> Option<f64> {
        self.component(family).map(|c| c.scale)
    }

    fn component(&self, family: Family) -> Option<&Component> {
        self.components.iter().find(|c| c.family == family)
    }

    /// Scaled, clamped energy of one family at `d` (J); the components sum to
    /// [`Combined::energy`].
    pub fn component_energy(&self, family: Family, d: f64) -> Option<f64> {
        self.component(family)
            .map(|c| c.evaluate(self.closest_approach, d).0)
    }

    /// Scaled, clamped force of one family at `d` (N); the components sum to
    /// [`Combined::force`].
    pub fn component_force(&self, family: Family, d: f64) -> Option<f64> {
        self.component(family)
            .map(|c| c.evaluate(self.closest_approach, d).1)
    }

    /// Total scaled, clamped energy at `d`, J.
    pub fn energy(&self, d: f64) -> f64 {
        self.components
            .iter()
            .map(|c| c.evaluate(self.closest_approach, d).0)
            .sum()
    }

    /// Total scaled, clamped force at `d`, N (positive = repulsive).
    pub fn force(&self, d: f64) -> f64 {
        self.components
            .iter()
            .map(|c| c.evaluate(self.closest_approach, d).1)
            .sum()
    }
}

impl SurfaceForce for Combined {
    fn energy(&self, d: f64) -> f64 {
        Combined::energy(self, d)
    }

    fn force(&self, d: f64) -> f64 {
        Combined::force(self, d)
    }
}

impl fmt::Debug for Combined {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Combined")
            .field("closest_approach", &self.closest_approach)
            .field(
                "components",
                &self
                    .components
                    .iter()
                    .map(|c| (c.family, c.scale))
                    .collect::<Vec<_>>(),
            )
            .finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// W = c/D: a law that diverges at contact, like van der Waals.
    struct InverseLaw(f64);

    impl SurfaceForce for InverseLaw {
        fn energy(&self, d: f64) -> f64 {
            self.0 / d
        }
        fn force(&self, d: f64) -> f64 {
            self.0 / (d * d)
        }
    }

    /// W = c exp(−D/λ) with λ = 1 nm.
    struct ExpLaw(f64);

    impl SurfaceForce for ExpLaw {
        fn energy(&self, d: f64) -> f64 {
            self.0 * (-d / 1e-9).exp()
        }
        fn force(&self, d: f64) -> f64 {
            self.0 / 1e-9 * (-d / 1e-9).exp()
        }
    }

    fn combined() -> Combined {
        Combined::new(0.4e-9)
            .unwrap()
            .with(Family::Vdw, Box::new(InverseLaw(-1e-27)), 0.5)
            .with(Family::Edl, Box::new(ExpLaw(1e-18)), 0.1)
    }

    #[test]
    fn geometry_radii_and_centre_distance() {
        let pp = PairGeometry::sphere_sphere(1e-6, 3e-6).unwrap();
        // 1·3/(1+3) µm = 0.75 µm; centre distance D + 4 µm.
        assert_relative_eq!(pp.effective_radius(), 0.75e-6, max_relative = 1e-15);
        assert_relative_eq!(pp.centre_distance(1e-9), 4.001e-6, max_relative = 1e-15);
        let pw = PairGeometry::sphere_plate(2.1e-6).unwrap();
        assert_eq!(pw.effective_radius(), 2.1e-6);
        assert_relative_eq!(pw.centre_distance(1e-9), 2.101e-6, max_relative = 1e-15);
    }

    #[test]
    fn invalid_radii_name_the_parameter() {
        let msg = PairGeometry::sphere_sphere(1e-6, -1e-6)
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("radius of the second particle") && msg.contains("> 0 m"),
            "{msg}"
        );
        let msg = PairGeometry::sphere_plate(0.0).unwrap_err().to_string();
        assert!(
            msg.starts_with("radius =") && msg.contains("> 0 m"),
            "{msg}"
        );
        assert!(PairGeometry::sphere_sphere(f64::NAN, 1e-6).is_err());
    }

    #[test]
    fn family_names_round_trip_and_unknown_lists_valid() {
        for f in Family::ALL {
            assert_eq!(f.name().parse::<Family>().unwrap(), f);
            assert_eq!(f.to_string(), f.name());
        }
        let msg = "dlvo".parse::<Family>().unwrap_err().to_string();
        assert!(
            msg.contains("\"dlvo\"") && msg.contains("vdw, edl, ab, steric"),
            "{msg}"
        );
    }

    #[test]
    fn combined_is_the_scaled_sum_above_closest_approach() {
        let c = combined();
        let d = 2e-9;
        // 0.5·(−1e-27/2e-9) + 0.1·1e-18·e^{−2} = −2.5e-19 + 1.353_352_8e-20 J
        let w = -2.5e-19 + 0.1e-18 * (-2.0f64).exp();
        assert_relative_eq!(c.energy(d), w, max_relative = 1e-14);
        // 0.5·(−1e-27/4e-18) + 0.1·1e-9·e^{−2} N
        let f = -1.25e-10 + 0.1e-9 * (-2.0f64).exp();
        assert_relative_eq!(c.force(d), f, max_relative = 1e-14);
        let sum: f64 = c
            .families()
            .map(|fam| c.component_force(fam, d).unwrap())
            .sum();
        assert_relative_eq!(sum, c.force(d), max_relative = 1e-15);
        assert_eq!(
            c.families().collect::<Vec<_>>(),
            vec![Family::Vdw, Family::Edl]
        );
        assert_eq!(c.scale(Family::Edl), Some(0.1));
        assert_eq!(c.component_force(Family::AcidBase, d), None);
    }

    #[test]
    fn combined_is_clamped_below_closest_approach() {
        let c = combined();
        let d_min = c.closest_approach();
        let f_min = c.force(d_min);
        // Constant force below D_min, also in overlap (D < 0).
        for d in [0.3e-9, 0.0, -2e-9] {
            assert_eq!(c.force(d), f_min);
            // Energy continues linearly: W(D) = W(D_min) + F(D_min)(D_min − D).
            assert_relative_eq!(
                c.energy(d),
                c.energy(d_min) + f_min * (d_min - d),
                max_relative = 1e-13
            );
        }
        // Continuous energy and force across D_min.
        let eps = 1e-9 * d_min;
        assert_relative_eq!(
            c.energy(d_min - eps),
            c.energy(d_min + eps),
            max_relative = 1e-7
        );
        assert_relative_eq!(
            c.force(d_min - eps),
            c.force(d_min + eps),
            max_relative = 1e-7
        );
        // F = −dW/dD also below D_min.
        let (d, h) = (0.2e-9, 1e-12);
        let fd = -(c.energy(d + h) - c.energy(d - h)) / (2.0 * h);
        assert_relative_eq!(fd, c.force(d), max_relative = 1e-6);
        // The clamp is per component and scaled.
        assert_relative_eq!(
            c.component_force(Family::Vdw, -1e-9).unwrap(),
            0.5 * -1e-27 / (d_min * d_min),
            max_relative = 1e-14
        );
    }

    #[test]
    fn adding_a_family_again_replaces_it() {
        let c = combined().with(Family::Vdw, Box::new(InverseLaw(-1e-27)), 0.1);
        assert_eq!(c.families().count(), 2);
        assert_eq!(c.scale(Family::Vdw), Some(0.1));
    }

    #[test]
    fn negative_closest_approach_is_rejected() {
        let msg = Combined::new(-1e-10).unwrap_err().to_string();
        assert!(
            msg.contains("closest approach") && msg.contains(">= 0 m"),
            "{msg}"
        );
        assert!(Combined::new(0.0).is_ok());
    }
}
