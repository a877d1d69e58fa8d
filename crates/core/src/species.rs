//! Particle species: a body (hard sphere or core–shell microgel, SPEC §1.4) made of a
//! material, with its hydrodynamic radius factor.

use serde::{Deserialize, Serialize};

use crate::contact::multi_hertz::Microgel;
use crate::error::{Check, Error, Result};
use crate::materials::Material;
use crate::simulation::BLOW_UP_OVERLAP;

/// Hydrodynamic radius / shell radius of a microgel (SPEC §1.4).
pub const MICROGEL_HYDRODYNAMIC_FACTOR: f64 = 0.975;

/// The shape and contact model of a species.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Body {
    /// Hard sphere of the given radius (m): Hertz contact.
    Hard {
        /// Radius, m.
        radius: f64,
    },
    /// Core–shell microgel: multi-Hertz contact (SPEC §1.4); the radius is the shell's.
    Microgel(Microgel),
}

/// A kind of particle. In a configuration the hydrodynamic factor may be left out: it is
/// then the body's (1 for a hard sphere, [`MICROGEL_HYDRODYNAMIC_FACTOR`] for a microgel).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "SpeciesInput")]
pub struct Species {
    /// Name used in inputs and outputs.
    pub name: String,
    /// Shape and contact model.
    pub body: Body,
    /// Surface chemistry and mechanics.
    pub material: Material,
    /// Hydrodynamic radius / contact radius (1 for hard spheres, 0.975 for microgels, SPEC §1.4).
    pub hydrodynamic_factor: f64,
}

/// A species as a configuration gives it: the hydrodynamic factor optional.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SpeciesInput {
    name: String,
    body: Body,
    material: Material,
    #[serde(default)]
    hydrodynamic_factor: Option<f64>,
}

impl From<SpeciesInput> for Species {
    fn from(s: SpeciesInput) -> Self {
        let body_factor = match s.body {
            Body::Hard { .. } => 1.0,
            Body::Microgel(_) => MICROGEL_HYDRODYNAMIC_FACTOR,
        };
        Self {
            name: s.name,
            body: s.body,
            material: s.material,
            hydrodynamic_factor: s.hydrodynamic_factor.unwrap_or(body_factor),
        }
    }
}

impl Species {
    /// A hard sphere of `diameter` (m).
    pub fn hard(name: impl Into<String>, diameter: f64, material: Material) -> Result<Self> {
        let d = Check::new("diameter", "m", diameter).positive()?;
        Self {
            name: name.into(),
            body: Body::Hard { radius: d / 2.0 },
            material,
            hydrodynamic_factor: 1.0,
        }
        .validated()
    }

    /// A core–shell microgel (SPEC §1.4) of `material` (its surface chemistry, density,
    /// restitution and friction; the moduli come from `gel`), hydrodynamic radius 0.975 of
    /// the shell's.
    pub fn microgel(name: impl Into<String>, gel: Microgel, material: Material) -> Result<Self> {
        Self {
            name: name.into(),
            body: Body::Microgel(gel),
            material,
            hydrodynamic_factor: MICROGEL_HYDRODYNAMIC_FACTOR,
        }
        .validated()
    }

    /// Checks the species.
    pub fn validated(self) -> Result<Self> {
        if self.name.trim().is_empty() {
            return Err(Error::Invalid {
                parameter: "species.name".into(),
                reason: "must not be empty".into(),
            });
        }
        match &self.body {
            Body::Hard { radius } => {
                Check::new(&format!("{}.radius", self.name), "m", *radius).positive()?;
            }
            Body::Microgel(g) => {
                Microgel::new(
                    g.shell_diameter,
                    g.core_diameter,
                    g.shell_young,
                    g.core_young,
                    g.poisson,
                )?;
            }
        }
        Check::new(
            &format!("{}.hydrodynamic_factor", self.name),
            "1",
            self.hydrodynamic_factor,
        )
        .open_closed(0.0, 1.0)?;
        let material = self.material.validated()?;
        Ok(Self { material, ..self })
    }

    /// Contact radius, m (the shell radius of a microgel).
    pub fn radius(&self) -> f64 {
        match &self.body {
            Body::Hard { radius } => *radius,
            Body::Microgel(g) => g.shell_diameter / 2.0,
        }
    }

    /// Overlap (fraction of [`Species::radius`]) beyond which a particle of this species
    /// has blown up: [`BLOW_UP_OVERLAP`] for a hard sphere; for a microgel the overlap
    /// at which two of its kind overlap their cores by that fraction of the core radius,
    /// 2(1 − c) + BLOW_UP_OVERLAP c with c = σ_c/σ_s (0.755 for the reference microgel):
    /// the soft shells are meant to interpenetrate (SPEC §1.4; the 300 mbar cake of
    /// 50 kPa shells reached 0.5 in equilibrium, its net forces 1e-10 N).
    pub fn blow_up_overlap(&self) -> f64 {
        match &self.body {
            Body::Hard { .. } => BLOW_UP_OVERLAP,
            Body::Microgel(g) => {
                let c = g.core_diameter / g.shell_diameter;
                2.0 * (1.0 - c) + BLOW_UP_OVERLAP * c
            }
        }
    }

    /// Mass, kg: density × 4/3 π a³.
    pub fn mass(&self) -> f64 {
        let a = self.radius();
        self.material.mechanical.density * 4.0 / 3.0 * std::f64::consts::PI * a * a * a
    }

    /// Moment of inertia of a solid sphere, 2/5 m a², kg m².
    pub fn inertia(&self) -> f64 {
        0.4 * self.mass() * self.radius().powi(2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::materials;

    #[test]
    fn microgels_may_overlap_their_shells_before_a_blow_up() {
        let m = materials::get("aps").unwrap();
        let hard = Species::hard("ps", 5e-6, m.clone()).unwrap();
        assert_eq!(hard.blow_up_overlap(), BLOW_UP_OVERLAP);
        // reference microgel, σ_c/σ_s = 0.83: 2 × 0.17 + 0.5 × 0.83 = 0.755 (hand-checked)
        let gel = Species::microgel("gel", Microgel::reference(), m).unwrap();
        assert!((gel.blow_up_overlap() - 0.755).abs() < 1e-12);
    }
}
