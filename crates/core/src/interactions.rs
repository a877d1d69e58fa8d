//! Assembly of the colloidal pair law of a material pair in a medium (SPEC §2): which
//! families act, with which parameters (Lifshitz or given Hamaker constant, surface
//! potentials from the zeta or titration model, van Oss ΔG_AB), clamped at the
//! closest approach and scaled per family and pair kind (pp / pw).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::colloid::acid_base::{AcidBase, delta_g_ab};
use crate::colloid::edl::{DoubleLayer, plate_reduced};
use crate::colloid::sei::{PlateLaw, SurfaceElement};
use crate::colloid::steric::Steric;
use crate::colloid::vdw::{HamakerForm, VanDerWaals};
use crate::colloid::{Combined, Family, PairGeometry};
use crate::error::{Check, Error, Result};
use crate::materials::Material;
use crate::properties::{Water, lifshitz_hamaker};
use crate::units::{BOLTZMANN, ELEMENTARY_CHARGE, VACUUM_PERMITTIVITY};

/// Which kind of pair a law is for; scale factors and Hamaker overrides are per kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PairKind {
    /// Particle–particle.
    Pp,
    /// Particle–wall.
    Pw,
}

/// Parameters of the optional steric power law W = ε_s (σ/r)^n (SPEC §2.5).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StericSpec {
    /// ε_s, J.
    pub strength: f64,
    /// σ, m.
    pub sigma: f64,
    /// n (stiffness), > 0.
    pub exponent: f64,
}

/// Scale factor of one family for the two pair kinds (the study uses 1, 0.5 and 0.1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KindScale {
    /// Particle–particle factor.
    pub pp: f64,
    /// Particle–wall factor.
    pub pw: f64,
}

/// The user's choice of colloidal interactions (Python `cd.XDLVO(...)` / `cd.DLVO(...)`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InteractionSpec {
    /// Families that act; xDLVO = vdW + EDL + acid–base, DLVO = vdW + EDL.
    pub families: Vec<Family>,
    /// Closest-approach distance D_min below which every family is held constant, m.
    pub closest_approach: f64,
    /// Derjaguin or full Hamaker form of van der Waals.
    pub hamaker_form: HamakerForm,
    /// Given Hamaker constant for particle–particle pairs, J (default: Lifshitz).
    pub hamaker_pp: Option<f64>,
    /// Given Hamaker constant for particle–wall pairs, J (default: Lifshitz).
    pub hamaker_pw: Option<f64>,
    /// Acid–base decay length λ, m (default: λ(T) of SPEC §3).
    pub decay_length: Option<f64>,
    /// Factor on every family of particle–particle pairs.
    pub scale_pp: f64,
    /// Factor on every family of particle–wall pairs.
    pub scale_pw: f64,
    /// Further per-family factors (multiply `scale_pp` / `scale_pw`).
    pub family_scale: BTreeMap<Family, KindScale>,
    /// Steric family parameters (required when `families` holds steric).
    pub steric: Option<StericSpec>,
    /// How the plate laws are carried to curved bodies: Derjaguin's approximation, or
    /// surface element integration ([`Integration`]).
    #[serde(skip_serializing_if = "Integration::is_default")]
    pub integration: Integration,
}

/// How the double-layer and acid–base laws (and van der Waals) are carried from plates to
/// spheres.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Integration {
    /// Derjaguin's approximation (D ≪ a), with Ohshima's sphere potential for the double
    /// layer: the study's forms.
    #[default]
    Derjaguin,
    /// Surface element integration ([`crate::colloid::sei`]): the double layer and
    /// acid–base integrated over the spheres' true curvature, van der Waals in Hamaker's
    /// exact sphere forms (which SEI reproduces for a sphere and a plate); steric stays in
    /// its Derjaguin form.
    SurfaceElement,
}

impl Integration {
    /// The default (Derjaguin): left out of a serialised configuration, so that
    /// configurations written before the setting read back unchanged.
    pub fn is_default(&self) -> bool {
        *self == Self::Derjaguin
    }
}

impl Default for InteractionSpec {
    fn default() -> Self {
        Self {
            families: vec![Family::Vdw, Family::Edl, Family::AcidBase],
            closest_approach: 0.158e-9,
            hamaker_form: HamakerForm::Derjaguin,
            hamaker_pp: None,
            hamaker_pw: None,
            decay_length: None,
            scale_pp: 1.0,
            scale_pw: 1.0,
            family_scale: BTreeMap::new(),
            steric: None,
            integration: Integration::Derjaguin,
        }
    }
}

/// The resolved parameters of one pair law, reported next to profiles so a user sees
/// what went in.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairParameters {
    /// Hamaker constant used, J.
    pub hamaker: f64,
    /// Whether it came from Lifshitz theory (false: given by the user).
    pub hamaker_lifshitz: bool,
    /// Surface potential of the first particle, V.
    pub potential_1: f64,
    /// Surface potential of the second particle or the wall, V.
    pub potential_2: f64,
    /// Debye length, m.
    pub debye_length: f64,
    /// Acid–base free energy of adhesion ΔG_AB(132), J/m².
    pub delta_g_ab: f64,
    /// Acid–base decay length, m.
    pub decay_length: f64,
}

/// A pair law ready to evaluate: the clamped, scaled sum and its parameters.
pub struct PairLaw {
    /// Sum of the active families.
    pub law: Combined,
    /// What went in.
    pub parameters: PairParameters,
}

impl InteractionSpec {
    /// Checks every number.
    pub fn validated(self) -> Result<Self> {
        Check::new("closest_approach", "m", self.closest_approach).positive()?;
        if let Some(a) = self.hamaker_pp {
            Check::new("hamaker_pp", "J", a).finite()?;
        }
        if let Some(a) = self.hamaker_pw {
            Check::new("hamaker_pw", "J", a).finite()?;
        }
        if let Some(l) = self.decay_length {
            Check::new("decay_length", "m", l).positive()?;
        }
        Check::new("scale_pp", "1", self.scale_pp).finite()?;
        Check::new("scale_pw", "1", self.scale_pw).finite()?;
        for (f, s) in &self.family_scale {
            Check::new(&format!("family_scale.{}.pp", f.name()), "1", s.pp).finite()?;
            Check::new(&format!("family_scale.{}.pw", f.name()), "1", s.pw).finite()?;
        }
        if self.families.contains(&Family::Steric) && self.steric.is_none() {
            return Err(Error::Invalid {
                parameter: "steric".into(),
                reason: "the steric family is on but no strength/sigma/exponent is given".into(),
            });
        }
        Ok(self)
    }

    fn scale(&self, family: Family, kind: PairKind) -> f64 {
        let extra = self.family_scale.get(&family);
        match kind {
            PairKind::Pp => self.scale_pp * extra.map_or(1.0, |s| s.pp),
            PairKind::Pw => self.scale_pw * extra.map_or(1.0, |s| s.pw),
        }
    }

    /// The plate–plate law per unit area of `family` (None for van der Waals, whose plate
    /// law takes only A, and for steric, which has none): the double layer
    /// 2 ε0 εr κ (kT/e)² Y1 Y2 e^{−κh} with the plates' Y = 4 tanh(eψ/4kT) of the
    /// `potentials` (V), acid–base ΔG e^{(D0 − h)/λ} of (ΔG J/m², λ m).
    fn plate_law(
        &self,
        family: Family,
        potentials: (f64, f64),
        (delta_g, decay_length): (f64, f64),
        medium: &Water,
    ) -> Result<Option<PlateLaw>> {
        Ok(match family {
            Family::Edl => {
                let t = medium.temperature;
                let kappa = 1.0 / medium.debye_length;
                let kt_e = BOLTZMANN * t / ELEMENTARY_CHARGE;
                let amplitude = 2.0
                    * VACUUM_PERMITTIVITY
                    * medium.permittivity
                    * kappa
                    * kt_e
                    * kt_e
                    * plate_reduced(potentials.0, t)
                    * plate_reduced(potentials.1, t);
                Some(PlateLaw::Exponential { amplitude, kappa })
            }
            Family::AcidBase => {
                let lambda = Check::new("acid-base decay length", "m", decay_length).positive()?;
                Some(PlateLaw::Exponential {
                    amplitude: delta_g * (self.closest_approach / lambda).exp(),
                    kappa: 1.0 / lambda,
                })
            }
            Family::Vdw | Family::Steric => None,
        })
    }

    /// The plate–plate laws of `particle` (radius `a`, m) against the wall `wall` in
    /// `medium`, each with its particle–wall scale and the range (m) past which it is
    /// negligible (ten decay lengths; 30 nm for van der Waals, whose roughness correction
    /// falls as the inverse cube of the gap): what a rough wall integrates
    /// ([`crate::colloid::rough`]). Steric, which has no plate law, is refused.
    pub fn plate_laws(
        &self,
        particle: &Material,
        wall: &Material,
        medium: &Water,
        a: f64,
    ) -> Result<Vec<(Family, PlateLaw, f64, f64)>> {
        let r = self.parameters(particle, wall, medium, PairGeometry::sphere_plate(a)?)?;
        let (hamaker, potentials) = (r.hamaker, (r.potential_1, r.potential_2));
        let (delta_g, decay_length) = (r.delta_g_ab, r.decay_length);
        let mut out = Vec::new();
        for &family in &self.families {
            let scale = self.scale(family, PairKind::Pw);
            let (law, range) = match family {
                Family::Vdw => (PlateLaw::VanDerWaals { hamaker }, 30e-9),
                Family::Steric => {
                    return Err(Error::Invalid {
                        parameter: "roughness".into(),
                        reason: "the steric family has no plate law to integrate over a rough \
                                 wall: leave it out of the families"
                            .into(),
                    });
                }
                _ => match self.plate_law(family, potentials, (delta_g, decay_length), medium)? {
                    Some(law @ PlateLaw::Exponential { kappa, .. }) => (law, 10.0 / kappa),
                    other => {
                        return Err(Error::Invalid {
                            parameter: "roughness".into(),
                            reason: format!(
                                "the {family:?} family has no exponential plate law ({other:?})"
                            ),
                        });
                    }
                },
            };
            out.push((family, law, scale, range));
        }
        Ok(out)
    }

    /// The double layer's plate–plate law of `particle` (radius `a`, m) against a patch
    /// of surface potential `zeta` (V) on `wall` in `medium` (the wall's own potential
    /// replaced by the patch's; [`InteractionSpec::plate_laws`] gives the wall's).
    pub fn patch_law(
        &self,
        particle: &Material,
        wall: &Material,
        medium: &Water,
        a: f64,
        zeta: f64,
    ) -> Result<PlateLaw> {
        let r = self.parameters(particle, wall, medium, PairGeometry::sphere_plate(a)?)?;
        let law = self.plate_law(
            Family::Edl,
            (r.potential_1, zeta),
            (r.delta_g_ab, r.decay_length),
            medium,
        )?;
        law.ok_or_else(|| Error::Invalid {
            parameter: "patches".into(),
            reason: "the double layer has no plate law here".into(),
        })
    }

    /// The resolved inputs of the pair law of `particle` and `other` in `medium` for
    /// `geometry`: the Hamaker constant (given per pair kind, or Lifshitz), both surface
    /// potentials, ΔG_AB and the acid–base decay length.
    fn parameters(
        &self,
        particle: &Material,
        other: &Material,
        medium: &Water,
        geometry: PairGeometry,
    ) -> Result<PairParameters> {
        let (given, a1, a2) = match geometry {
            PairGeometry::SphereSphere { a1, a2 } => (self.hamaker_pp, a1, a2),
            PairGeometry::SpherePlate { a } => (self.hamaker_pw, a, a),
        };
        Ok(PairParameters {
            hamaker: given
                .unwrap_or_else(|| lifshitz_hamaker(&particle.optical, &other.optical, medium)),
            hamaker_lifshitz: given.is_none(),
            potential_1: particle.surface_potential(medium, a1)?,
            potential_2: other.surface_potential(medium, a2)?,
            debye_length: medium.debye_length,
            delta_g_ab: delta_g_ab(
                &particle.surface_tension,
                &other.surface_tension,
                &medium.surface_tension,
            ),
            decay_length: self.decay_length.unwrap_or(medium.acid_base_decay_length),
        })
    }

    /// Builds the law between `particle` (radius of `geometry`) and `other` (a second
    /// particle or a wall, as `geometry` says) in `medium`.
    pub fn pair_law(
        &self,
        particle: &Material,
        other: &Material,
        medium: &Water,
        geometry: PairGeometry,
    ) -> Result<PairLaw> {
        let kind = match geometry {
            PairGeometry::SphereSphere { .. } => PairKind::Pp,
            PairGeometry::SpherePlate { .. } => PairKind::Pw,
        };
        let parameters = self.parameters(particle, other, medium, geometry)?;
        let PairParameters {
            hamaker,
            potential_1,
            potential_2,
            delta_g_ab: delta_g,
            decay_length,
            ..
        } = parameters;
        let mut law = Combined::new(self.closest_approach)?;
        let sei = self.integration == Integration::SurfaceElement;
        for &family in &self.families {
            let scale = self.scale(family, kind);
            law = match family {
                Family::Vdw if sei => law.with(
                    family,
                    Box::new(VanDerWaals::new(hamaker, geometry, HamakerForm::Full)?),
                    scale,
                ),
                Family::Edl | Family::AcidBase if sei => {
                    let plate = self
                        .plate_law(
                            family,
                            (potential_1, potential_2),
                            (delta_g, decay_length),
                            medium,
                        )?
                        .expect("the double layer and acid–base have plate laws");
                    law.with(
                        family,
                        Box::new(SurfaceElement::new(plate, geometry)?),
                        scale,
                    )
                }
                Family::Vdw => law.with(
                    family,
                    Box::new(VanDerWaals::new(hamaker, geometry, self.hamaker_form)?),
                    scale,
                ),
                Family::Edl => law.with(
                    family,
                    Box::new(DoubleLayer::new(
                        potential_1,
                        potential_2,
                        medium.debye_length,
                        medium.permittivity,
                        medium.temperature,
                        geometry,
                    )?),
                    scale,
                ),
                Family::AcidBase => law.with(
                    family,
                    Box::new(AcidBase::new(
                        delta_g,
                        decay_length,
                        self.closest_approach,
                        geometry,
                    )?),
                    scale,
                ),
                Family::Steric => {
                    let s = self.steric.ok_or_else(|| Error::Invalid {
                        parameter: "steric".into(),
                        reason: "the steric family is on but no parameters are given".into(),
                    })?;
                    law.with(
                        family,
                        Box::new(Steric::new(s.strength, s.sigma, s.exponent, geometry)?),
                        scale,
                    )
                }
            };
        }
        Ok(PairLaw { law, parameters })
    }
}
