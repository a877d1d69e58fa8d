//! The DEM simulation: particles, walls, colloid and contact models, a prescribed or
//! coupled fluid, and the step loop (DESIGN "Data flow").

use serde::{Deserialize, Serialize};

use crate::Vec3;
use crate::analysis::events::{EventDetector, EventSpec};
use crate::brownian::{self, Brownian, Mobility, Thermostat};
use crate::colloid::PairGeometry;
use crate::colloid::lubrication::Lubrication;
use crate::colloid::table::ForceTable;
use crate::contact::hertz::HertzPair;
use crate::contact::multi_hertz::MultiHertz;
use crate::domain::Domain;
use crate::error::{Check, Error, Result};
use crate::flow::{CouplingView, Flow, FluidCoupling};
use crate::forces::{self, ForceContext, History, PairModel, PairSprings, ParticleOutput};
use crate::integrate;
use crate::interactions::InteractionSpec;
use crate::lubricated_pairs::LubricatedPairs;
use crate::materials::Material;
use crate::neighbor::NeighborList;
use crate::overlap::CentreHash;
use crate::pair_noise::{self, PairBath};
use crate::particles::ParticleSet;
use crate::properties::{Water, WaterConfig};
use crate::species::{Body, Species};
use crate::timestep::{Damper, Spring, TimestepReport, adhesive_contact_bound, rayleigh_time};
use crate::timing::{StepTimings, lap};
use crate::walls::mobility::{self, WallDrag, WallMobility};
use crate::walls::{Wall, WallContact, WallShape};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

/// Nodes of each colloid force table (cubic Hermite; error ≈ 1e-10 of max |F|, see
/// `colloid::table`).
pub const TABLE_NODES: usize = 1024;
/// Relative force level defining the colloid cut-off distance (SPEC §2).
pub const TABLE_CUTOFF: f64 = 1e-6;
/// Particles are reordered along a Morton curve every this many steps (on a fixed step
/// schedule, so a restarted run reorders at the same steps as the uninterrupted one).
pub const SORT_EVERY: u64 = 1000;
/// Below this many particles the reordering is not worth its cost.
pub const SORT_MIN_PARTICLES: usize = 4096;
/// Overlap (fraction of the radius) beyond which a run of hard spheres is stopped as
/// blown up (microgels: [`Species::blow_up_overlap`]).
pub const BLOW_UP_OVERLAP: f64 = 0.5;
/// Allowed initial overlap, as a fraction of the smaller radius.
pub const OVERLAP_TOLERANCE: f64 = 0.01;
/// Insertion attempts between two questions whether to stop (a few milliseconds).
pub const INTERRUPT_ATTEMPTS: u64 = 1 << 16;
/// Largest distance a particle may move in one step, in its radii, before the run stops
/// as blown up (half a radius, as [`BLOW_UP_OVERLAP`]): a stable step moves an impact at
/// the design speed by ~1e-3 radii.
pub const RUNAWAY_STEP: f64 = 0.5;

/// Squeeze-film lubrication settings (SPEC §2.6).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LubricationSpec {
    /// Gap below which the force is held constant, m.
    pub min_gap: f64,
    /// Gap beyond which it is off, m (default a/2 of the smallest particle).
    pub range: Option<f64>,
    /// Integrate the damper explicitly, as a force in the force loop (what granular codes
    /// and the original study do): then the step must stay below m*/c of the stiffest
    /// pair (SPEC §1.5), which [`Simulation::suggest_timestep`] reports and the run
    /// enforces. Default false: the exact implicit update of `integrate`.
    #[serde(default)]
    pub explicit: bool,
}

/// A wall with its material.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    /// Name (for outputs).
    pub name: String,
    /// Geometry.
    pub shape: WallShape,
    /// Material (contact and colloid laws).
    pub material: Material,
    /// Contact only: no colloid forces between particles and this wall (e.g. the top and
    /// bottom faces of the microchannel study, SPEC §6.1). Lubrication still acts.
    #[serde(default)]
    pub contact_only: bool,
}

/// The whole configuration of a DEM run, stored verbatim in outputs.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationConfig {
    /// The medium.
    pub medium: WaterConfig,
    /// Species.
    pub species: Vec<Species>,
    /// Walls.
    #[serde(default)]
    pub walls: Vec<WallSpec>,
    /// Box.
    pub domain: Domain,
    /// Colloid forces (None: contact only).
    #[serde(default)]
    pub interactions: Option<InteractionSpec>,
    /// Lubrication (None: off).
    #[serde(default)]
    pub lubrication: Option<LubricationSpec>,
    /// Prescribed flow (None: no fluid forces at all).
    #[serde(default)]
    pub flow: Option<Flow>,
    /// Gravity, m/s² (buoyancy included).
    #[serde(default)]
    pub gravity: Vec3,
    /// Time step, s.
    pub dt: f64,
    /// Random seed (insertion).
    #[serde(default)]
    pub seed: u64,
    /// Verlet skin, m (default 10 % of the smallest radius).
    #[serde(default)]
    pub skin: Option<f64>,
    /// Run even when `dt` exceeds the stable bound of [`Simulation::suggest_timestep`].
    #[serde(default)]
    pub allow_unstable_dt: bool,
    /// Microscopic event log (None: off; [`crate::analysis::events`]).
    #[serde(default)]
    pub events: Option<EventSpec>,
    /// Brownian motion ([`crate::brownian`]; default `auto`: on for the species whose
    /// Péclet number says it matters, with a fluid; off for the studies' 4–5 µm spheres).
    #[serde(default, skip_serializing_if = "Brownian::is_default")]
    pub brownian: Brownian,
    /// Near-wall correction of the drag and of the Brownian noise
    /// ([`crate::walls::mobility`]; default `off`). Needs a flow or a fluid; replaces the
    /// sphere–wall squeeze film of `lubrication`, whose 6πηa²/h is its close limit.
    #[serde(default, skip_serializing_if = "WallMobility::is_default")]
    pub wall_mobility: WallMobility,
    /// Inertia (density) scaling S ≥ 1 (default 1: none). Every particle's inertial mass
    /// and moment of inertia are S times its own; its weight and buoyancy are not. The
    /// stable step grows by √S (the contact time t ∝ √m). A colloid whose relaxation time
    /// S m/γ stays far below the flow's time scales keeps its overdamped trajectory: the
    /// force balance that decides attachment and detachment is unchanged (SPEC §1.5).
    #[serde(default = "unit_scale", skip_serializing_if = "is_unit_scale")]
    pub inertia_scale: f64,
}

fn unit_scale() -> f64 {
    1.0
}

#[allow(clippy::trivially_copy_pass_by_ref)] // serde's skip_serializing_if signature
fn is_unit_scale(s: &f64) -> bool {
    *s == 1.0
}

impl SimulationConfig {
    /// Inertial mass of a particle of species `s`, kg: S × density × 4/3 π a³.
    pub fn inertial_mass(&self, s: &Species) -> f64 {
        self.inertia_scale * s.mass()
    }

    /// Inertial moment of a particle of species `s`, kg m²: S × 2/5 m a².
    pub fn inertial_moment(&self, s: &Species) -> f64 {
        self.inertia_scale * s.inertia()
    }
}

/// Impact speed at which the Hertz collision-time bound is checked before a run, m/s
/// (colloids at membranes move at mm/s–cm/s).
pub const CHECK_SPEED: f64 = 0.01;

/// How many particles an insertion places.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InsertionTarget {
    /// Exactly this many.
    Count(usize),
    /// Enough to fill this volume fraction of the region.
    VolumeFraction(f64),
}

/// The force loop's read-only context from a simulation's fields: a macro rather than a
/// method, so that each field is borrowed on its own beside the loop's mutable borrows of
/// the particles and outputs.
macro_rules! force_context {
    ($sim:expr) => {
        ForceContext {
            domain: &$sim.config.domain,
            neighbors: &$sim.neighbors,
            pair_models: &$sim.pair_models,
            wall_models: &$sim.wall_models,
            walls: &$sim.walls,
            n_species: $sim.config.species.len(),
            range: $sim.range,
            dt: $sim.config.dt,
            gravity: $sim.config.gravity,
            fluid_density: $sim.water.density,
            inertia_scale: $sim.config.inertia_scale,
        }
    };
}

/// A running simulation.
pub struct Simulation {
    config: SimulationConfig,
    water: Water,
    particles: ParticleSet,
    neighbors: NeighborList,
    pair_models: Vec<PairModel>,
    wall_models: Vec<PairModel>,
    walls: Vec<Wall>,
    hydrodynamic_factor: Vec<f64>,
    /// Tangential springs of the particle pairs.
    springs: PairSprings,
    /// Tangential springs of each particle's wall contacts, sorted by key.
    wall_springs: Vec<Vec<History>>,
    outputs: Vec<ParticleOutput>,
    /// The lubricated pairs of the last force evaluation.
    lubricated_pairs: LubricatedPairs,
    /// Some pair or wall model has lubrication (integrated implicitly unless
    /// `lubrication_explicit`).
    lubricated: bool,
    /// The damper acts as an explicit force (LubricationSpec::explicit).
    lubrication_explicit: bool,
    /// Largest overlap / radius of the last force evaluation.
    max_overlap_ratio: f64,
    /// Scratch: the effective forces of the last half kick, for the lubrication sweep.
    kicked: Vec<Vec3>,
    /// Each particle's kick factors, reused while its drag, mass and inertia repeat.
    kick_memo: integrate::KickMemo,
    /// kT per species (0: no Brownian motion), seed and mobility of the Brownian kicks.
    thermostat: Thermostat,
    /// Each particle's Brownian kick factors.
    brownian_memo: brownian::Memo,
    /// Some species has Brownian motion: with a fluid, the steps run the Brownian kicks
    /// and the fluid's drag is exact ([`CouplingView::exact_drag`]).
    thermal: bool,
    /// Each particle's near-wall drag (empty with `wall_mobility = off`), from the
    /// positions of the last force evaluation.
    wall_drag: Vec<WallDrag>,
    /// Scratch of the near-wall drag's wall queries.
    wall_scratch: Vec<WallContact>,
    /// The largest move of the last Brownian step in radii, with that particle's id.
    brownian_move: Option<(f64, u64)>,
    hydro_radius: Vec<f64>,
    /// Particles deleted because their centre left the domain through each face (x-, x+,
    /// y-, y+, z-, z+) on a non-periodic axis ([`Simulation::escaped`]).
    escaped: [u64; 6],
    range: f64,
    time: f64,
    steps: u64,
    forces_valid: bool,
    rng: Pcg64,
    fluid: Option<Box<dyn FluidCoupling>>,
    events: Option<EventDetector>,
    timings: StepTimings,
}

fn pair_model(
    spec: &SimulationConfig,
    water: &Water,
    a: &Species,
    b: Option<&Species>,
    wall: Option<&Material>,
) -> Result<PairModel> {
    let (ra, ma) = (a.radius(), spec.inertial_mass(a));
    let (geometry, hertz, other) = match (b, wall) {
        (Some(b), _) => (
            PairGeometry::sphere_sphere(ra, b.radius())?,
            HertzPair::new(
                &a.material.mechanical,
                ra,
                ma,
                &b.material.mechanical,
                b.radius(),
                spec.inertial_mass(b),
            )?,
            &b.material,
        ),
        (None, Some(w)) => (
            PairGeometry::sphere_plate(ra)?,
            HertzPair::new(
                &a.material.mechanical,
                ra,
                ma,
                &w.mechanical,
                f64::INFINITY,
                f64::INFINITY,
            )?,
            w,
        ),
        (None, None) => unreachable!("a pair model has a partner"),
    };
    let colloid = match &spec.interactions {
        Some(i) => {
            let law = i.pair_law(&a.material, other, water, geometry)?;
            Some(ForceTable::with_cutoff(
                &law.law,
                i.closest_approach,
                TABLE_CUTOFF,
                TABLE_NODES,
            )?)
        }
        None => None,
    };
    let lubrication = match &spec.lubrication {
        Some(l) => {
            let rmin = spec
                .species
                .iter()
                .map(Species::radius)
                .fold(f64::INFINITY, f64::min);
            let range = l.range.unwrap_or(0.5 * rmin);
            Some(Lubrication::new(
                water.viscosity,
                geometry,
                l.min_gap,
                range,
            )?)
        }
        None => None,
    };
    let multi_hertz = match (&a.body, b.map(|b| &b.body), wall) {
        (Body::Hard { .. }, None | Some(Body::Hard { .. }), _) => None,
        (Body::Microgel(g), Some(Body::Microgel(h)), _) if g == h => Some(MultiHertz::pair(g)),
        (Body::Microgel(g), None, Some(w)) => Some(MultiHertz::wall(
            g,
            w.mechanical.young,
            w.mechanical.poisson,
        )?),
        _ => {
            return Err(Error::Invalid {
                parameter: "species".into(),
                reason: format!(
                    "contacts between {:?} and {:?} are not modelled: SPEC §1.4 defines \
                     microgel–microgel (identical gels) and microgel–wall contacts only",
                    a.name,
                    b.map_or("a wall", |b| b.name.as_str())
                ),
            });
        }
    };
    // I* = I_a I_b/(I_a + I_b) (the rolling law's regularisation, SPEC §1.3); I_a at a wall
    let (ia, ib) = (spec.inertial_moment(a), b.map(|b| spec.inertial_moment(b)));
    let inertia_eff = match ib {
        Some(ib) => ia * ib / (ia + ib),
        None => ia,
    };
    Ok(
        PairModel::new(hertz, multi_hertz, colloid, lubrication, inertia_eff).with_damper(
            ma,
            b.map_or(f64::INFINITY, |b| spec.inertial_mass(b)),
            spec.dt,
        ),
    )
}

/// Stiffness (N/m) that bounds an explicit step for a colloid law: the largest
/// restoring stiffness −dF/dD at its stable equilibria (F changing from repulsive to
/// attractive with growing D — the secondary minima), where a particle can oscillate.
/// Elsewhere the force is bounded (held constant below the closest approach), so a
/// particle crossing the steep van der Waals zone at contact cannot go unstable there;
/// the adhesive contact itself is bounded by the Hertz collision time. Sampled on 2000
/// log-spaced separations from the closest approach to the cut-off.
fn table_stiffness(t: &ForceTable) -> f64 {
    let (lo, hi) = (t.d_min(), t.cutoff());
    let n = 2000;
    let ratio = (hi / lo).ln() / n as f64;
    let d = |k: usize| lo * (ratio * k as f64).exp();
    (0..n)
        .filter(|&k| t.force(d(k)) > 0.0 && t.force(d(k + 1)) <= 0.0)
        .map(|k| (t.force(d(k)) - t.force(d(k + 1))) / (d(k + 1) - d(k)))
        .fold(0.0, f64::max)
}

/// What a colloid law adds to a contact: the attraction held in contact, −F(D_min) (N,
/// 0 when repulsive there), and the well energy a pair gains falling from the law's
/// highest point (its barrier, or zero beyond the cut-off) to the closest approach,
/// max W − W(D_min) (J, ≥ 0); W sampled as in [`table_stiffness`].
fn table_adhesion(t: &ForceTable) -> (f64, f64) {
    let (lo, hi) = (t.d_min(), t.cutoff());
    let n = 2000;
    let ratio = (hi / lo).ln() / n as f64;
    let top = (0..=n)
        .map(|k| t.energy(lo * (ratio * k as f64).exp()))
        .fold(0.0, f64::max);
    ((-t.force(lo)).max(0.0), (top - t.energy(lo)).max(0.0))
}

/// A cell hash of sphere centres for non-overlapping random insertion: cells at least
/// one largest diameter wide, indices wrapped on periodic axes.
struct InsertionGrid {
    domain: Domain,
    n: [i64; 3],
    width: Vec3,
    cells: std::collections::HashMap<[i64; 3], Vec<(Vec3, f64)>>,
}

impl InsertionGrid {
    fn new(domain: Domain, cell: f64) -> Self {
        let l = domain.lengths();
        let n = [0, 1, 2].map(|a| ((l[a] / cell).floor() as i64).max(1));
        let width = Vec3::new(l[0] / n[0] as f64, l[1] / n[1] as f64, l[2] / n[2] as f64);
        Self {
            domain,
            n,
            width,
            cells: Default::default(),
        }
    }

    fn wrap(&self, c: [i64; 3]) -> [i64; 3] {
        [0, 1, 2].map(|a| {
            if self.domain.periodic[a] {
                c[a].rem_euclid(self.n[a])
            } else {
                c[a].clamp(0, self.n[a] - 1)
            }
        })
    }

    fn key(&self, x: &Vec3) -> [i64; 3] {
        self.wrap([0, 1, 2].map(|a| ((x[a] - self.domain.lo[a]) / self.width[a]).floor() as i64))
    }

    fn insert(&mut self, x: Vec3, r: f64) {
        let k = self.key(&x);
        self.cells.entry(k).or_default().push((x, r));
    }

    fn free(&self, x: &Vec3, r: f64) -> bool {
        let k = self.key(x);
        let mut seen = Vec::with_capacity(27);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let c = self.wrap([k[0] + dx, k[1] + dy, k[2] + dz]);
                    if seen.contains(&c) {
                        continue;
                    }
                    seen.push(c);
                    if let Some(list) = self.cells.get(&c)
                        && list
                            .iter()
                            .any(|(y, b)| self.domain.minimum_image(y - x).norm() < r + b)
                    {
                        return false;
                    }
                }
            }
        }
        true
    }
}

impl Simulation {
    /// Validates the configuration and builds every model.
    pub fn new(config: SimulationConfig) -> Result<Self> {
        if config.species.is_empty() {
            return Err(Error::Invalid {
                parameter: "species".into(),
                reason: "at least one species is needed".into(),
            });
        }
        if config.species.len() > u16::MAX as usize {
            return Err(Error::Invalid {
                parameter: "species".into(),
                reason: "too many species".into(),
            });
        }
        let species: Vec<Species> = config
            .species
            .iter()
            .cloned()
            .map(Species::validated)
            .collect::<Result<_>>()?;
        let config = SimulationConfig { species, ..config };
        Check::new("dt", "s", config.dt).positive()?;
        Check::new("inertia_scale", "1", config.inertia_scale).within(1.0, 1e6)?;
        for k in 0..3 {
            Check::new("gravity", "m/s^2", config.gravity[k]).finite()?;
        }
        let domain = Domain::new(config.domain.lo, config.domain.hi, config.domain.periodic)?;
        let config = SimulationConfig {
            domain,
            flow: config.flow.clone().map(Flow::validated).transpose()?,
            ..config
        };
        let water = config.medium.resolve()?;
        let interactions = config
            .interactions
            .clone()
            .map(InteractionSpec::validated)
            .transpose()?;
        let config = SimulationConfig {
            interactions,
            ..config
        };
        let walls = config
            .walls
            .iter()
            .map(|w| {
                w.material.clone().validated()?;
                // a plane across a periodic axis: particles wrap into its solid side
                if let WallShape::Plane { normal, .. } = &w.shape
                    && let Some(a) = (0..3).find(|&a| {
                        config.domain.periodic[a] && normal[a].abs() > 1e-12 * normal.norm()
                    })
                {
                    return Err(Error::Invalid {
                        parameter: format!("walls.{}", w.name),
                        reason: format!(
                            "the plane's normal has a component along the periodic axis {}: \
                             particles would wrap into its solid (make the axis closed, or \
                             the plane parallel to it)",
                            ["x", "y", "z"][a]
                        ),
                    });
                }
                Wall::new(w.name.clone(), w.shape.clone())
            })
            .collect::<Result<Vec<_>>>()?;
        let ns = config.species.len();
        let mut pair_models = Vec::with_capacity(ns * ns);
        for a in 0..ns {
            for b in 0..ns {
                let (lo, hi) = (a.min(b), a.max(b));
                pair_models.push(pair_model(
                    &config,
                    &water,
                    &config.species[lo],
                    Some(&config.species[hi]),
                    None,
                )?);
            }
        }
        let mut wall_models = Vec::with_capacity(ns * walls.len());
        for s in &config.species {
            for w in &config.walls {
                let mut model = pair_model(&config, &water, s, None, Some(&w.material))?;
                if w.contact_only {
                    model.colloid = None;
                }
                if config.wall_mobility != WallMobility::Off {
                    model.lubrication = None;
                }
                wall_models.push(model);
            }
        }
        let rmin = config
            .species
            .iter()
            .map(Species::radius)
            .fold(f64::INFINITY, f64::min);
        let skin = Check::new("skin", "m", config.skin.unwrap_or(0.1 * rmin)).positive()?;
        let range = pair_models.iter().map(PairModel::range).fold(0.0, f64::max);
        let rmax = config
            .species
            .iter()
            .map(Species::radius)
            .fold(0.0, f64::max);
        let reach = 2.0 * rmax + range;
        for k in 0..3 {
            let l = config.domain.lengths()[k];
            if config.domain.periodic[k] && l < 2.0 * reach {
                return Err(Error::Invalid {
                    parameter: "domain".into(),
                    reason: format!(
                        "periodic axis {k} is {l:e} m long, shorter than twice the interaction reach \
                         2·(2 a_max + range) = {:e} m: the minimum image would be ambiguous",
                        2.0 * reach
                    ),
                });
            }
        }
        let hydrodynamic_factor = config
            .species
            .iter()
            .map(|s| s.hydrodynamic_factor)
            .collect();
        let rng = Pcg64::seed_from_u64(config.seed);
        let thermostat = Thermostat {
            seed: config.seed,
            kt: config
                .species
                .iter()
                .map(|s| {
                    if config.brownian.applies(s, &water) {
                        water.thermal_energy()
                    } else {
                        0.0
                    }
                })
                .collect(),
            mobility: Mobility::bulk(water.viscosity),
        };
        let mut sim = Self {
            neighbors: NeighborList::new(skin)?,
            config,
            water,
            particles: ParticleSet::default(),
            pair_models,
            wall_models,
            walls,
            hydrodynamic_factor,
            springs: PairSprings::default(),
            wall_springs: Vec::new(),
            outputs: Vec::new(),
            lubricated_pairs: LubricatedPairs::default(),
            lubricated: false,
            lubrication_explicit: false,
            max_overlap_ratio: 0.0,
            kicked: Vec::new(),
            kick_memo: integrate::KickMemo::default(),
            thermostat,
            brownian_memo: brownian::Memo::default(),
            thermal: false,
            wall_drag: Vec::new(),
            wall_scratch: Vec::new(),
            brownian_move: None,
            hydro_radius: Vec::new(),
            escaped: [0; 6],
            range,
            time: 0.0,
            steps: 0,
            forces_valid: false,
            rng,
            fluid: None,
            events: None,
            timings: StepTimings::default(),
        };
        sim.thermal = sim.thermostat.kt.iter().any(|&kt| kt > 0.0);
        sim.lubricated = sim
            .pair_models
            .iter()
            .chain(&sim.wall_models)
            .any(|m| m.lubrication.is_some());
        sim.lubrication_explicit = sim.config.lubrication.is_some_and(|l| l.explicit);
        sim.fluid = sim
            .config
            .flow
            .clone()
            .map(|f| Box::new(f) as Box<dyn FluidCoupling>);
        let report = sim.suggest_timestep(CHECK_SPEED)?;
        if sim.config.dt > report.stable && !sim.config.allow_unstable_dt {
            return Err(Error::OutOfRange {
                parameter: "dt".into(),
                unit: "s",
                value: sim.config.dt,
                valid: format!(
                    "<= {:e} s, the {:?} bound (suggested {:e} s; set allow_unstable_dt to force)",
                    report.stable, report.limited_by, report.suggested
                ),
            });
        }
        if let Some(spec) = sim.config.events {
            let rules =
                crate::analysis::thresholds::rules_with(&sim, spec.bond_gap, spec.wall_gap)?;
            sim.events = Some(EventDetector::new(spec, rules)?);
        }
        Ok(sim)
    }

    /// Time-step bounds of this system (SPEC §1.5) for impacts at `speed` (m/s).
    pub fn suggest_timestep(&self, speed: f64) -> Result<TimestepReport> {
        let speed = Check::new("speed", "m/s", speed).positive()?;
        let rayleigh = self
            .config
            .species
            .iter()
            .map(|s| {
                let m = &s.material.mechanical;
                let density = self.config.inertia_scale * m.density;
                rayleigh_time(s.radius(), density, m.young, m.poisson)
            })
            .fold(f64::INFINITY, f64::min);
        let models = || self.pair_models.iter().chain(self.wall_models.iter());
        let hertz = models()
            .map(|m| m.hertz.collision_time(speed))
            .fold(f64::INFINITY, f64::min);
        let lubrication = models()
            .filter_map(|m| {
                m.lubrication.as_ref().map(|l| Damper {
                    m_eff: m.hertz.m_eff,
                    coefficient: l.coefficient(l.min_gap()),
                })
            })
            .min_by(|a, b| (a.m_eff / a.coefficient).total_cmp(&(b.m_eff / b.coefficient)));
        let colloid = models()
            .filter_map(|m| {
                m.colloid.as_ref().map(|t| Spring {
                    m_eff: m.hertz.m_eff,
                    stiffness: table_stiffness(t),
                })
            })
            .min_by(|a, b| (a.m_eff / a.stiffness).total_cmp(&(b.m_eff / b.stiffness)));
        let adhesive = models()
            .filter_map(|m| {
                let (adhesion, well) = m.colloid.as_ref().map(table_adhesion)?;
                (adhesion > 0.0 || well > 0.0)
                    .then(|| adhesive_contact_bound(&m.hertz, speed, adhesion, well))
            })
            .min_by(f64::total_cmp);
        TimestepReport::new(
            rayleigh,
            hertz,
            lubrication,
            !self.lubrication_explicit,
            colloid,
        )?
        .with_adhesive_contact(adhesive)
    }

    /// The species of index `index`.
    pub fn species(&self, index: usize) -> Result<&Species> {
        self.config
            .species
            .get(index)
            .ok_or_else(|| Error::Invalid {
                parameter: "species".into(),
                reason: format!(
                    "index {index} but only {} species are defined",
                    self.config.species.len()
                ),
            })
    }

    /// Adds particles of species `species` (index) at `positions` with `velocities`
    /// (zero if None). Refuses positions outside the box, non-finite values and overlaps
    /// beyond [`OVERLAP_TOLERANCE`] of the smaller radius; returns the new ids.
    pub fn add_particles(
        &mut self,
        species: usize,
        positions: &[Vec3],
        velocities: Option<&[Vec3]>,
    ) -> Result<Vec<u64>> {
        self.add_particles_overlapping(species, positions, velocities, OVERLAP_TOLERANCE)
    }

    /// [`Simulation::add_particles`] accepting overlaps (with other particles and with
    /// walls) up to `max_overlap` × the smaller radius (≥ [`OVERLAP_TOLERANCE`], below
    /// 0.5): a packing from another code, to be relaxed by
    /// [`Simulation::relax_overlaps`] before the first step.
    pub fn add_particles_overlapping(
        &mut self,
        species: usize,
        positions: &[Vec3],
        velocities: Option<&[Vec3]>,
        max_overlap: f64,
    ) -> Result<Vec<u64>> {
        if !(OVERLAP_TOLERANCE..0.5).contains(&max_overlap) {
            return Err(Error::OutOfRange {
                parameter: "max_overlap".into(),
                unit: "1 (overlap / radius)",
                value: max_overlap,
                valid: format!("[{OVERLAP_TOLERANCE}, 0.5)"),
            });
        }
        let tolerance = max_overlap;
        let s = self.species(species)?;
        if let Some(v) = velocities
            && v.len() != positions.len()
        {
            return Err(Error::Invalid {
                parameter: "velocities".into(),
                reason: format!("{} velocities for {} positions", v.len(), positions.len()),
            });
        }
        let (a, m, inertia) = (
            s.radius(),
            self.config.inertial_mass(s),
            self.config.inertial_moment(s),
        );
        let domain = self.config.domain;
        for (k, x) in positions.iter().enumerate() {
            if !(x.iter().all(|c| c.is_finite())) {
                return Err(Error::Invalid {
                    parameter: "positions".into(),
                    reason: format!("particle {k}: non-finite position"),
                });
            }
            if !domain.contains(x) {
                return Err(Error::Invalid {
                    parameter: "positions".into(),
                    reason: format!(
                        "particle {k} at ({:e}, {:e}, {:e}) m is outside the domain",
                        x.x, x.y, x.z
                    ),
                });
            }
            if let Some(v) = velocities
                && !v[k].iter().all(|c| c.is_finite())
            {
                return Err(Error::Invalid {
                    parameter: "velocities".into(),
                    reason: format!("particle {k}: non-finite velocity"),
                });
            }
        }
        // inside a wall: a sphere overlapping a solid beyond the tolerance
        let mut contacts = Vec::new();
        for (k, x) in positions.iter().enumerate() {
            for w in &self.walls {
                w.contacts(x, a, &mut contacts);
                if let Some(c) = contacts.iter().find(|c| a - c.distance > tolerance * a) {
                    return Err(Error::Invalid {
                        parameter: "positions".into(),
                        reason: format!(
                            "particle {k} lies {:e} m into the wall '{}' (tolerance {:e} m)",
                            a - c.distance,
                            w.name,
                            tolerance * a
                        ),
                    });
                }
            }
        }
        // overlap check against existing and new particles
        let largest = self.particles.radius.iter().fold(a, |m, r| m.max(*r));
        let mut hash = CentreHash::new(&domain, largest);
        for (x, r) in self.particles.x.iter().zip(&self.particles.radius) {
            hash.insert(*x, *r);
        }
        for (k, x) in positions.iter().enumerate() {
            if let Some((overlap, allowed)) = hash.first_overlap(x, a, tolerance) {
                return Err(Error::Invalid {
                    parameter: "positions".into(),
                    reason: format!(
                        "particle {k} overlaps another by {overlap:e} m (tolerance {allowed:e} m)"
                    ),
                });
            }
            hash.insert(*x, a);
        }
        self.springs.stash(&self.neighbors, &self.particles.id);
        self.neighbors.invalidate();
        let mut ids = Vec::with_capacity(positions.len());
        for (k, x) in positions.iter().enumerate() {
            let v = velocities.map_or(Vec3::zeros(), |v| v[k]);
            ids.push(
                self.particles
                    .push(species as u16, *x, v, Vec3::zeros(), a, m, inertia),
            );
            self.wall_springs.push(Vec::new());
            self.outputs.push(ParticleOutput::default());
            self.hydro_radius
                .push(a * self.hydrodynamic_factor[species]);
        }
        self.forces_valid = false;
        if let Some(f) = self.fluid.as_mut() {
            f.particles_changed();
        }
        Ok(ids)
    }

    /// Removes the particles' overlaps with each other and with the walls until the
    /// largest is at most `target` × the smaller radius, moving only positions (FIRE on
    /// the elastic Hertz energy, [`crate::relax`]); velocities and spins are kept. For a
    /// packing added with [`Simulation::add_particles_overlapping`], before the first
    /// step. An error when `max_iterations` do not reach the target, or a particle is
    /// pushed out of the domain.
    pub fn relax_overlaps(
        &mut self,
        target: f64,
        max_iterations: u64,
    ) -> Result<crate::relax::RelaxReport> {
        let packing = crate::relax::Packing {
            domain: &self.config.domain,
            pair_models: &self.pair_models,
            wall_models: &self.wall_models,
            walls: &self.walls,
            n_species: self.config.species.len(),
        };
        let saved = self.particles.x.clone();
        let report = crate::relax::relax(
            &mut self.particles,
            &packing,
            (target, max_iterations),
            self.neighbors.skin(),
        );
        if report.is_err() {
            // an error leaves the packing as it was
            self.particles.x = saved;
        }
        self.springs.stash(&self.neighbors, &self.particles.id);
        self.neighbors.invalidate();
        self.forces_valid = false;
        if let Some(f) = self.fluid.as_mut() {
            f.particles_changed();
        }
        report
    }

    /// Inserts particles of `species` at random non-overlapping positions inside the box
    /// [lo, hi] (clear of walls and of every particle, periodic images included): `count`
    /// of them, or as many as reach `volume_fraction` of the box. Centres keep a radius
    /// from the box faces, except across a periodic axis the box spans. Uses the run's seeded
    /// generator (part of the checkpoint). Fails after `max_attempts` rejected draws. The
    /// new particles move with the fluid where they are (a feed enters with its flow; at
    /// rest without a fluid).
    pub fn insert_random(
        &mut self,
        species: usize,
        lo: Vec3,
        hi: Vec3,
        target: InsertionTarget,
        max_attempts: u64,
    ) -> Result<Vec<u64>> {
        self.insert_into_flow(species, lo, hi, target, max_attempts, None)
    }

    /// As [`Simulation::insert_random`], with the positions distributed as the flux of a
    /// uniform suspension through planes normal to `along` (the flow direction), when
    /// given: a candidate x is kept with probability max(0, u(x)·n) / w_max, u the fluid
    /// velocity there and w_max its largest value in the box (from 256 draws, raised when
    /// a candidate exceeds it). A suspension of volume fraction φ entering with a
    /// non-uniform flow carries φ u(x)·n per unit area (SPEC §10, the feed as a flux);
    /// placed uniformly instead, the particles crowd where the flow is slow (near no-slip
    /// walls) once they move off. Needs a flow into the box along `along`.
    pub fn insert_into_flow(
        &mut self,
        species: usize,
        lo: Vec3,
        hi: Vec3,
        target: InsertionTarget,
        max_attempts: u64,
        along: Option<Vec3>,
    ) -> Result<Vec<u64>> {
        self.insert_interruptibly(species, lo, hi, target, max_attempts, along, &mut || false)
    }

    /// As [`Simulation::insert_into_flow`], asking `stop` every [`INTERRUPT_ATTEMPTS`]
    /// attempts whether to give up (e.g. on Ctrl-C): then nothing is inserted and the
    /// error says so.
    #[allow(clippy::too_many_arguments)]
    pub fn insert_interruptibly(
        &mut self,
        species: usize,
        lo: Vec3,
        hi: Vec3,
        target: InsertionTarget,
        max_attempts: u64,
        along: Option<Vec3>,
        stop: &mut dyn FnMut() -> bool,
    ) -> Result<Vec<u64>> {
        let s = self.species(species)?;
        let a = s.radius();
        let region = Domain::new(lo, hi, [false; 3])?;
        let volume: f64 = (0..3).map(|k| region.lengths()[k]).product();
        let count = match target {
            InsertionTarget::Count(n) => n,
            InsertionTarget::VolumeFraction(phi) => {
                let phi = Check::new("volume_fraction", "1", phi).open_closed(0.0, 0.6)?;
                (phi * volume / (4.0 / 3.0 * std::f64::consts::PI * a.powi(3))).round() as usize
            }
        };
        // a particle's arrays, outputs, neighbour lists and insertion cells
        crate::memory::check("count", count as f64, 600.0)?;
        for k in 0..3 {
            if hi[k] - lo[k] < 2.0 * a {
                return Err(Error::Invalid {
                    parameter: "insertion region".into(),
                    reason: format!(
                        "axis {k} is {:e} m wide, narrower than a particle ({:e} m)",
                        hi[k] - lo[k],
                        2.0 * a
                    ),
                });
            }
        }
        let domain = self.config.domain;
        let wraps: [bool; 3] = std::array::from_fn(|k| {
            domain.periodic[k] && lo[k] <= domain.lo[k] && hi[k] >= domain.hi[k]
        });
        let rmax = self.particles.radius.iter().cloned().fold(a, f64::max);
        let mut grid = InsertionGrid::new(domain, 2.0 * rmax);
        for i in 0..self.particles.len() {
            grid.insert(self.particles.x[i], self.particles.radius[i]);
        }
        let mut new = Vec::with_capacity(count);
        let mut attempts = 0;
        let mut scratch: Vec<WallContact> = Vec::new();
        let flux = self.flux_weight(lo, hi, along, count)?;
        let mut w_max = flux.as_ref().map_or(0.0, |f| f.1);
        while new.len() < count {
            attempts += 1;
            if attempts % INTERRUPT_ATTEMPTS == 0 && stop() {
                return Err(Error::Invalid {
                    parameter: "insertion".into(),
                    reason: format!(
                        "interrupted after {attempts} attempts ({} of {count} placed); \
                         nothing was inserted",
                        new.len()
                    ),
                });
            }
            if attempts > max_attempts {
                return Err(Error::Invalid {
                    parameter: "insertion".into(),
                    reason: format!(
                        "placed {} of {count} particles in {max_attempts} attempts: region too full",
                        new.len()
                    ),
                });
            }
            let mut x = Vec3::zeros();
            for k in 0..3 {
                // a region spanning a periodic axis has no faces there: centres anywhere
                let margin = if wraps[k] { 0.0 } else { a };
                x[k] = lo[k] + margin + (hi[k] - lo[k] - 2.0 * margin) * self.rng.random::<f64>();
            }
            if !domain.contains(&x) || !grid.free(&x, a) {
                continue;
            }
            if let Some((n, _)) = flux {
                let w = self
                    .fluid
                    .as_ref()
                    .map_or(0.0, |f| f.velocity_at(&x).dot(&n));
                w_max = w_max.max(w);
                if w <= 0.0 || w < w_max * self.rng.random::<f64>() {
                    continue;
                }
            }
            let clear_of_walls = self.walls.iter().all(|w| {
                w.contacts(&x, a, &mut scratch);
                scratch.iter().all(|c| c.distance >= a)
            });
            if clear_of_walls {
                grid.insert(x, a);
                new.push(x);
            }
        }
        let v: Vec<Vec3> = match &self.fluid {
            Some(f) => new.iter().map(|x| f.velocity_at(x)).collect(),
            None => vec![Vec3::zeros(); new.len()],
        };
        self.add_particles(species, &new, Some(&v))
    }

    /// The flow direction of a flux-weighted insertion and the largest flux u·n over 256
    /// draws in the box [lo, hi] (None: positions uniform).
    fn flux_weight(
        &mut self,
        lo: Vec3,
        hi: Vec3,
        along: Option<Vec3>,
        count: usize,
    ) -> Result<Option<(Vec3, f64)>> {
        let Some(n) = along else { return Ok(None) };
        let norm = n.norm();
        if !(norm.is_finite() && norm > 0.0) {
            return Err(Error::Invalid {
                parameter: "along".into(),
                reason: format!("the flow direction {n:?} must be a finite non-zero vector"),
            });
        }
        let n = n / norm;
        if count == 0 {
            return Ok(Some((n, 0.0)));
        }
        let Some(f) = self.fluid.as_ref() else {
            return Err(Error::Invalid {
                parameter: "along".into(),
                reason: "a flux-weighted insertion needs a fluid or a prescribed flow".into(),
            });
        };
        let mut w_max: f64 = 0.0;
        for _ in 0..256 {
            let x: Vec3 = Vec3::from_fn(|k, _| lo[k] + (hi[k] - lo[k]) * self.rng.random::<f64>());
            w_max = w_max.max(f.velocity_at(&x).dot(&n));
        }
        if w_max <= 0.0 {
            return Err(Error::Invalid {
                parameter: "along".into(),
                reason: format!(
                    "no flow enters the insertion box along {:?} (largest u·n {w_max:e} m/s)",
                    n.as_slice()
                ),
            });
        }
        Ok(Some((n, w_max)))
    }

    /// Deletes the particles whose centre lies in the box [lo, hi] (an outlet region);
    /// returns how many.
    pub fn delete_in(&mut self, lo: Vec3, hi: Vec3) -> usize {
        let region = Domain {
            lo,
            hi,
            periodic: [false; 3],
        };
        let keep: Vec<bool> = self
            .particles
            .x
            .iter()
            .map(|x| !region.contains(x))
            .collect();
        let removed = keep.iter().filter(|k| !**k).count();
        if removed > 0 {
            self.retain(&keep);
        }
        removed
    }

    /// Deletes the particles with the given ids (unknown ids are ignored); returns how many
    /// were removed (e.g. the non-attached ones before a backwash, SPEC §7).
    pub fn delete_ids(&mut self, ids: &[u64]) -> usize {
        let gone: std::collections::HashSet<u64> = ids.iter().copied().collect();
        let keep: Vec<bool> = self
            .particles
            .id
            .iter()
            .map(|id| !gone.contains(id))
            .collect();
        let removed = keep.iter().filter(|k| !**k).count();
        if removed > 0 {
            self.retain(&keep);
        }
        removed
    }

    /// Where the steps' time went since the simulation was built or restored
    /// ([`crate::timing`]).
    pub fn timings(&self) -> StepTimings {
        let current = self.fluid.as_ref().and_then(|f| f.timings());
        let coupling = match (self.timings.coupling, current) {
            (Some(mut retired), Some(c)) => {
                retired += c;
                Some(retired)
            }
            (retired, c) => c.or(retired),
        };
        StepTimings {
            coupling,
            ..self.timings
        }
    }

    /// Integral state of the coupled fluid (None without one or for a prescribed flow).
    pub fn fluid_observables(&self) -> Option<crate::flow::FluidObservables> {
        self.fluid.as_ref().and_then(|f| f.observables())
    }

    fn retain(&mut self, keep: &[bool]) {
        self.springs.stash(&self.neighbors, &self.particles.id);
        self.neighbors.invalidate();
        self.particles.retain(keep);
        let mut k = 0;
        self.wall_springs.retain(|_| {
            k += 1;
            keep[k - 1]
        });
        let mut k = 0;
        self.hydro_radius.retain(|_| {
            k += 1;
            keep[k - 1]
        });
        self.outputs.truncate(self.particles.len());
        self.forces_valid = false;
        if let Some(f) = self.fluid.as_mut() {
            f.particles_changed();
        }
    }

    /// The complete restartable state.
    pub fn checkpoint(&self) -> crate::io::Checkpoint {
        crate::io::Checkpoint {
            time: self.time,
            steps: self.steps,
            particles: self.particles.clone(),
            histories: self.histories(),
            rng: serde_json::to_string(&self.rng).unwrap_or_default(),
            fluid: self.fluid.as_ref().and_then(|f| f.state()),
            events: self.events.as_ref().map(|e| e.state().clone()),
            forces_pending: !self.forces_valid,
            escaped: self.escaped,
        }
    }

    /// Rebuilds a simulation from its configuration and a checkpoint; continues to the
    /// same trajectory as the uninterrupted run.
    pub fn from_checkpoint(config: SimulationConfig, state: crate::io::Checkpoint) -> Result<Self> {
        let state = state.validated()?;
        let mut sim = Self::new(config)?;
        let n = state.particles.len();
        let kinds = sim.config.species.len();
        if let Some(k) = state
            .particles
            .species
            .iter()
            .position(|&s| s as usize >= kinds)
        {
            return Err(Error::Invalid {
                parameter: "checkpoint/species".into(),
                reason: format!(
                    "particle id {} has species {}, but the configuration defines {kinds}",
                    state.particles.id[k], state.particles.species[k]
                ),
            });
        }
        // a particle that left through an open face since its last deletion may lie just
        // outside; one a domain length or more away is no state this run can reach
        let domain = sim.config.domain;
        let reach = domain.lengths().max();
        let far =
            |x: &Vec3| (0..3).any(|a| x[a] < domain.lo[a] - reach || x[a] > domain.hi[a] + reach);
        if let Some(k) = state.particles.x.iter().position(far) {
            let x = state.particles.x[k];
            return Err(Error::Invalid {
                parameter: "checkpoint/x".into(),
                reason: format!(
                    "particle id {} at ({:e}, {:e}, {:e}) m is a domain length or more \
                     outside the domain",
                    state.particles.id[k], x.x, x.y, x.z
                ),
            });
        }
        if state.histories.len() != n {
            return Err(Error::Invalid {
                parameter: "checkpoint".into(),
                reason: format!("{} histories for {n} particles", state.histories.len()),
            });
        }
        sim.rng = serde_json::from_str(&state.rng).map_err(|e| Error::Invalid {
            parameter: "checkpoint.rng".into(),
            reason: e.to_string(),
        })?;
        sim.hydro_radius = (0..n)
            .map(|i| {
                state.particles.radius[i]
                    * sim.hydrodynamic_factor[state.particles.species[i] as usize]
            })
            .collect();
        let mut pairs = Vec::new();
        sim.wall_springs = state
            .histories
            .into_iter()
            .zip(&state.particles.id)
            .map(|(list, &id)| {
                let (walls, partners): (Vec<History>, Vec<History>) =
                    list.into_iter().partition(|h| h.key & (1 << 63) != 0);
                pairs.extend(
                    partners
                        .into_iter()
                        .map(|h| (id.min(h.key), id.max(h.key), h.xi)),
                );
                walls
            })
            .collect();
        sim.springs.set(pairs);
        sim.particles = state.particles;
        // the inertia follows this configuration's scale, not the checkpoint's (a clog
        // filtered at S = 1 may be backwashed at another S); the same values at the same S
        for i in 0..n {
            let s = &sim.config.species[sim.particles.species[i] as usize];
            sim.particles.mass[i] = sim.config.inertial_mass(s);
            sim.particles.inertia[i] = sim.config.inertial_moment(s);
        }
        sim.outputs = vec![ParticleOutput::default(); n];
        sim.time = state.time;
        sim.steps = state.steps;
        sim.forces_valid = !state.forces_pending;
        sim.escaped = state.escaped;
        if let (Some(detector), Some(events)) = (sim.events.as_mut(), state.events) {
            detector.restore(events);
        }
        if sim.lubricated {
            sim.restore_lubricated_pairs()?;
        }
        Ok(sim)
    }

    /// The lubricated pairs of the force evaluation that preceded the checkpoint (the
    /// first implicit half-step sweep uses them), recomputed from the positions: they
    /// depend on nothing else, so the restart continues bit-identically.
    fn restore_lubricated_pairs(&mut self) -> Result<()> {
        self.neighbors.build(
            &self.config.domain,
            &self.particles.x,
            &self.particles.radius,
            self.range,
        )?;
        let ctx = force_context!(self);
        forces::lubricated_pairs(&self.particles, &ctx, &mut self.lubricated_pairs);
        Ok(())
    }

    /// Couples a fluid (e.g. the finite-volume solver of `colloidem-fluid`), replacing the
    /// prescribed flow of the configuration.
    pub fn set_fluid(&mut self, fluid: Box<dyn FluidCoupling>) {
        // the replaced fluid's exchanges stay in the timings (`timings.coupling` holds
        // those of the fluids before the current one)
        self.timings.coupling = self.timings().coupling;
        self.fluid = Some(fluid);
        self.forces_valid = false;
    }

    /// Couples a fluid that continues the coupled fluid's state under its own boundary
    /// conditions: a following stage of a run on the same grid (pressure steps after a
    /// filtration, SPEC §7) takes over the flow, the voidage, the exchange field and the
    /// held drags, so the cake keeps the flow it had instead of meeting the clean
    /// membrane's. Without a coupled fluid it is [`Simulation::set_fluid`]; a state that
    /// does not fit `fluid` (another grid) is an error and keeps the fluid as it was.
    pub fn continue_fluid(&mut self, mut fluid: Box<dyn FluidCoupling>) -> Result<()> {
        if let Some(state) = self.fluid.as_ref().and_then(|f| f.state()) {
            fluid.restore(&state)?;
        }
        self.set_fluid(fluid);
        Ok(())
    }

    /// Couples a fluid restored from a checkpoint (its state continues; unlike
    /// [`Simulation::set_fluid`] the checkpoint's forces stay valid, so the run continues
    /// the same trajectory).
    pub fn restore_fluid(
        &mut self,
        mut fluid: Box<dyn FluidCoupling>,
        state: &crate::flow::FluidState,
    ) -> Result<()> {
        fluid.restore(state)?;
        self.fluid = Some(fluid);
        Ok(())
    }

    /// The coupled fluid, if any (e.g. for its [`FluidCoupling::last_balance`]).
    pub fn fluid(&self) -> Option<&dyn FluidCoupling> {
        self.fluid.as_deref()
    }

    /// Sets the angular velocities of all particles (rad/s), e.g. to launch rolling.
    pub fn set_angular_velocities(&mut self, w: &[Vec3]) -> Result<()> {
        if w.len() != self.particles.len() || !w.iter().all(|x| x.iter().all(|c| c.is_finite())) {
            return Err(Error::Invalid {
                parameter: "angular_velocities".into(),
                reason: format!(
                    "need {} finite vectors (rad/s), got {}",
                    self.particles.len(),
                    w.len()
                ),
            });
        }
        self.particles.w.copy_from_slice(w);
        self.forces_valid = false;
        Ok(())
    }

    /// Per particle: its springs with particles (key = partner id) and walls, sorted by key.
    fn histories(&self) -> Vec<Vec<History>> {
        let index: std::collections::HashMap<u64, usize> = self
            .particles
            .id
            .iter()
            .enumerate()
            .map(|(k, &id)| (id, k))
            .collect();
        let mut out = self.wall_springs.clone();
        for (a, b, xi) in self.springs.springs(&self.neighbors, &self.particles.id) {
            if let (Some(&ia), Some(&ib)) = (index.get(&a), index.get(&b)) {
                out[ia].push(History { key: b, xi });
                out[ib].push(History { key: a, xi });
            }
        }
        for list in &mut out {
            list.sort_unstable_by_key(|h| h.key);
        }
        out
    }

    /// The forces at the current positions; with `exchange`, also the fluid exchange when
    /// the step is one of the coupling's. The forces a `step` call first recomputes after
    /// an insertion, deletion or restart are computed without it: the exchange of step
    /// k belongs to step k's own force evaluation (after its drift), so an insertion at
    /// an exchange step does not step the fluid twice, and a restarted run exchanges at
    /// the same steps as the uninterrupted one.
    fn compute_forces(&mut self, exchange: bool) -> Result<()> {
        let mut t = std::time::Instant::now();
        if self
            .neighbors
            .needs_rebuild(&self.config.domain, &self.particles.x)
        {
            self.springs.stash(&self.neighbors, &self.particles.id);
            self.neighbors.build(
                &self.config.domain,
                &self.particles.x,
                &self.particles.radius,
                self.range,
            )?;
            t = lap(t, &mut self.timings.neighbors);
        }
        let ctx = force_context!(self);
        self.max_overlap_ratio = forces::compute(
            &mut self.particles,
            &ctx,
            &mut self.springs,
            (&mut self.outputs, &mut self.lubricated_pairs),
            &mut self.wall_springs,
        );
        t = lap(t, &mut self.timings.pairs);
        let p = &mut self.particles;
        p.damping.fill(0.0);
        if let Some(fluid) = self.fluid.as_mut() {
            let view = CouplingView {
                x: &p.x,
                v: &p.v,
                w: &p.w,
                hydrodynamic_radius: &self.hydro_radius,
                mass: &p.mass,
                dt: self.config.dt,
                viscosity: self.water.viscosity,
                exact_drag: self.thermal || self.config.wall_mobility != WallMobility::Off,
            };
            if exchange && self.steps % fluid.interval().max(1) == 0 {
                fluid.exchange(&view, self.time)?;
                t = lap(t, &mut self.timings.exchange);
            }
            fluid.add_forces(&view, &mut p.f, &mut p.t, &mut p.damping);
            lap(t, &mut self.timings.fluid_forces);
            if self.config.wall_mobility != WallMobility::Off {
                self.update_wall_drag();
            }
        }
        if self.lubricated && self.lubrication_explicit {
            integrate::explicit_lubrication(&mut self.particles, &self.lubricated_pairs);
        }
        Ok(())
    }

    /// Each particle's near-wall drag at the current positions: the walls within
    /// [`mobility::RANGE`] hydrodynamic radii of its surface (gap = centre distance − a_h).
    fn update_wall_drag(&mut self) {
        let law = self.config.wall_mobility;
        let p = &self.particles;
        self.wall_drag.resize(p.len(), WallDrag::BULK);
        let mut near: [(f64, Vec3); 8] = [(0.0, Vec3::zeros()); 8];
        for k in 0..p.len() {
            let a = self.hydro_radius[k];
            let mut count = 0;
            for w in &self.walls {
                w.contacts(&p.x[k], a * (1.0 + mobility::RANGE), &mut self.wall_scratch);
                for c in &self.wall_scratch {
                    // the nearest eight faces (more only in the corners of meshes)
                    if count < near.len() {
                        near[count] = (c.distance - a, c.normal);
                        count += 1;
                    }
                }
            }
            self.wall_drag[k] = WallDrag::new(law, a, &near[..count]);
        }
    }

    /// A half kick and the implicit lubrication over half a step; with a fluid, the
    /// lubrication takes the kick's effective forces (its drag is in the kick).
    fn lubricated_half_kick(&mut self, dt: f64) {
        let p = &mut self.particles;
        if self.fluid.is_some() {
            self.kicked.resize(p.len(), Vec3::zeros());
            integrate::half_kick_effective(p, dt, &mut self.kick_memo, &mut self.kicked);
            integrate::lubricate(p, Some(&self.kicked), &self.lubricated_pairs);
        } else {
            integrate::half_kick(p, dt, &mut self.kick_memo);
            integrate::lubricate(p, None, &self.lubricated_pairs);
        }
    }

    /// A Brownian half kick (`half` 0 before the drift, 1 after the forces) and, when
    /// lubricated implicitly, the lubrication sweep with the kick's effective forces and
    /// the lubricated pairs' noise and drift ([`pair_noise`]).
    fn brownian_half_kick(&mut self, dt: f64, half: usize, implicit: bool) {
        let p = &mut self.particles;
        self.kicked.resize(p.len(), Vec3::zeros());
        brownian::half_kick(
            p,
            &self.hydro_radius,
            &self.wall_drag,
            &self.thermostat,
            (dt, self.steps, half),
            &mut self.brownian_memo,
            &mut self.kicked,
        );
        if implicit && !self.thermal {
            integrate::lubricate(p, Some(&self.kicked), &self.lubricated_pairs);
        } else if implicit {
            // the sweep with the other forces, then each pair's response to them made
            // that of its whole resistance, its noise and its drift
            integrate::lubricate(p, None, &self.lubricated_pairs);
            if let Some(spec) = self.config.lubrication {
                let bath = PairBath {
                    seed: self.thermostat.seed,
                    memo: &self.brownian_memo,
                    wall_drag: &self.wall_drag,
                    viscosity: self.water.viscosity,
                    min_gap: spec.min_gap,
                };
                pair_noise::half_kick(p, &self.lubricated_pairs, &bath, (dt, self.steps, half));
            }
        }
    }

    /// Whether the steps run the Brownian kicks: some species has Brownian motion, or
    /// the drag has a near-wall correction, and a fluid gives the drag. With `brownian =
    /// on` or a `wall_mobility` and no fluid, an error.
    fn brownian_active(&self) -> Result<bool> {
        let walls = self.config.wall_mobility != WallMobility::Off;
        if walls && self.fluid.is_none() {
            return Err(Error::Invalid {
                parameter: "wall_mobility".into(),
                reason: format!(
                    "{:?} corrects the fluid's drag near walls but there is no fluid: set a \
                     prescribed flow (e.g. Quiescent) or couple a fluid",
                    self.config.wall_mobility.name()
                ),
            });
        }
        let thermal = self.thermal || walls;
        if thermal && self.fluid.is_none() && self.config.brownian == Brownian::On {
            return Err(Error::Invalid {
                parameter: "brownian".into(),
                reason: "Brownian motion is on but there is no fluid to give the drag: set a \
                         prescribed flow (e.g. Quiescent) or couple a fluid"
                    .into(),
            });
        }
        Ok(thermal && self.fluid.is_some())
    }

    /// Advances `n` steps. Stops at the first non-finite value with the step, particle id
    /// and cause.
    pub fn step(&mut self, n: u64) -> Result<()> {
        let start = std::time::Instant::now();
        // The steps run on a worker of the thread pool (the caller waits once), so that
        // each parallel loop of a step forks from there: called from outside the pool,
        // every loop handed its work to the pool and slept until it was done — two
        // context switches per loop, 20 % of a one-thread study-1 run.
        let out = rayon::scope(|_| self.step_untimed(n));
        lap(start, &mut self.timings.total);
        out
    }

    fn step_untimed(&mut self, n: u64) -> Result<()> {
        let dt = self.config.dt;
        let exact = self.brownian_active()?;
        if !self.forces_valid {
            self.compute_forces(false)?;
            self.forces_valid = true;
        }
        let domain = self.config.domain;
        let implicit = self.lubricated && !self.lubrication_explicit;
        for _ in 0..n {
            if exact {
                self.brownian_half_kick(dt, 0, implicit);
                let (moved, k) = brownian::largest_move(&self.particles, dt);
                self.brownian_move = Some((moved, self.particles.id.get(k).copied().unwrap_or(0)));
                integrate::drift(&mut self.particles, dt, &domain);
            } else if implicit {
                self.lubricated_half_kick(dt);
                integrate::drift(&mut self.particles, dt, &domain);
            } else {
                integrate::kick_drift(&mut self.particles, dt, &domain, &mut self.kick_memo);
            }
            if !domain.periodic.iter().all(|p| *p) {
                self.remove_escaped();
            }
            if self.steps % SORT_EVERY == 0 && self.particles.len() >= SORT_MIN_PARTICLES {
                self.sort_for_locality()?;
            }
            self.compute_forces(true)?;
            let finite = if exact {
                self.brownian_half_kick(dt, 1, implicit);
                integrate::is_finite(&self.particles)
            } else if implicit {
                self.lubricated_half_kick(dt);
                integrate::is_finite(&self.particles)
            } else {
                integrate::half_kick_is_finite(&mut self.particles, dt, &mut self.kick_memo)
            };
            self.steps += 1;
            self.timings.steps += 1;
            self.time += dt;
            self.check_finite(finite, exact.then_some(self.brownian_move).flatten())?;
            if let Some(events) = self.events.as_mut() {
                let state =
                    crate::analysis::State::of(&self.config.domain, &self.particles, &self.walls);
                events.after_step(self.steps, self.time, &state, &self.particles.v)?;
            }
        }
        Ok(())
    }

    /// Deletes the particles whose centre has left the domain through a face of a
    /// non-periodic axis and counts them per face. Such a face is open: a closed one is a
    /// wall, and a particle crossing a wall is stopped first by the overlap and runaway
    /// checks ([`Simulation::check_finite`]). Runs between the drift and the force
    /// evaluation, so the forces of the step no longer see the particle.
    fn remove_escaped(&mut self) {
        let d = &self.config.domain;
        let mut keep: Option<Vec<bool>> = None;
        for (i, x) in self.particles.x.iter().enumerate() {
            let face = (0..3).find_map(|a| match () {
                _ if d.periodic[a] => None,
                _ if x[a] < d.lo[a] => Some(2 * a),
                _ if x[a] > d.hi[a] => Some(2 * a + 1),
                _ => None,
            });
            if let Some(f) = face {
                self.escaped[f] += 1;
                keep.get_or_insert_with(|| vec![true; self.particles.len()])[i] = false;
            }
        }
        if let Some(keep) = keep {
            self.retain(&keep);
        }
    }

    /// Particles deleted so far because they left the domain through each face (order
    /// x-, x+, y-, y+, z-, z+; always 0 on periodic axes). Kept in checkpoints.
    pub fn escaped(&self) -> [u64; 6] {
        self.escaped
    }

    /// Reorders every per-particle array along a Morton curve of the neighbour cells and
    /// rebuilds the neighbour lists (DESIGN "Performance plan").
    fn sort_for_locality(&mut self) -> Result<()> {
        let rmax = self.particles.radius.iter().cloned().fold(0.0, f64::max);
        let cell = 2.0 * rmax + self.range + self.neighbors.skin();
        let order = crate::neighbor::morton_order(&self.config.domain, &self.particles.x, cell);
        self.springs.stash(&self.neighbors, &self.particles.id);
        self.neighbors.invalidate();
        self.particles.permute(&order);
        if let Some(f) = self.fluid.as_mut() {
            f.particles_reordered(&order);
        }
        let permute = |v: &mut Vec<Vec<History>>| {
            let mut old = std::mem::take(v);
            v.extend(order.iter().map(|&k| std::mem::take(&mut old[k as usize])));
        };
        permute(&mut self.wall_springs);
        self.hydro_radius = order
            .iter()
            .map(|&k| self.hydro_radius[k as usize])
            .collect();
        self.neighbors.build(
            &self.config.domain,
            &self.particles.x,
            &self.particles.radius,
            self.range,
        )
    }

    /// Stops a blown-up run; `speed`: the quick test's largest velocity component, None
    /// when a position or velocity is not finite. A particle also blows up when it moves
    /// more than [`RUNAWAY_STEP`] of its radius in one step (a runaway that wraps through
    /// a periodic box or leaves it would otherwise go unseen).
    /// A Brownian step (`brownian`: its largest move in radii and that particle's id)
    /// checks the move of its drift instead of ‖v‖ Δt.
    fn check_finite(&self, speed: Option<f64>, brownian: Option<(f64, u64)>) -> Result<()> {
        let species = &self.config.species;
        let lowest = species
            .iter()
            .map(Species::blow_up_overlap)
            .fold(f64::INFINITY, f64::min);
        let dt = self.config.dt;
        let slow = |v: f64| match brownian {
            Some((moved, _)) => moved <= RUNAWAY_STEP,
            None => {
                v * 3f64.sqrt() * dt
                    <= RUNAWAY_STEP
                        * species
                            .iter()
                            .map(Species::radius)
                            .fold(f64::INFINITY, f64::min)
            }
        };
        if let Some(v) = speed
            && self.max_overlap_ratio <= lowest
            && slow(v)
        {
            return Ok(());
        }
        let p = &self.particles;
        for i in 0..p.len() {
            let overlap = self.outputs[i].max_overlap_ratio;
            let limit = species[p.species[i] as usize].blow_up_overlap();
            let step = match brownian {
                Some((moved, id)) if id == p.id[i] => moved,
                Some(_) => 0.0,
                None => p.v[i].norm() * dt / p.radius[i],
            };
            let cause = if !p.x[i].iter().all(|c| c.is_finite()) {
                "a non-finite position".to_string()
            } else if !p.v[i].iter().all(|c| c.is_finite()) {
                "a non-finite velocity".to_string()
            } else if !p.w[i].iter().all(|c| c.is_finite()) {
                "a non-finite angular velocity".to_string()
            } else if overlap > limit {
                format!(
                    "an overlap of {:.0} % of its radius (its species' limit: {:.0} %)",
                    100.0 * overlap,
                    100.0 * limit
                )
            } else if step > RUNAWAY_STEP {
                format!(
                    "a speed of {:e} m/s: it moves {:.2} of its radius per step (limit {})",
                    if brownian.is_some() {
                        step * p.radius[i] / dt
                    } else {
                        p.v[i].norm()
                    },
                    step,
                    RUNAWAY_STEP
                )
            } else {
                continue;
            };
            return Err(Error::Invalid {
                parameter: "simulation".into(),
                reason: format!(
                    "blew up at step {} (t = {:e} s): particle id {} has {cause} (force {:?} N); reduce dt",
                    self.steps,
                    self.time,
                    p.id[i],
                    p.total_force(i).as_slice()
                ),
            });
        }
        Ok(())
    }

    /// Runs until `time` (s).
    pub fn run_until(&mut self, time: f64) -> Result<()> {
        let remaining = ((time - self.time) / self.config.dt).round();
        if remaining > 0.0 {
            self.step(remaining as u64)?;
        }
        Ok(())
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps done.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The particles.
    pub fn particles(&self) -> &ParticleSet {
        &self.particles
    }

    /// The resolved medium.
    pub fn water(&self) -> &Water {
        &self.water
    }

    /// The configuration.
    pub fn config(&self) -> &SimulationConfig {
        &self.config
    }

    /// Contacts (overlaps) of each particle at the last force evaluation.
    pub fn contact_counts(&self) -> Vec<u32> {
        self.outputs.iter().map(|o| o.contacts()).collect()
    }

    /// The pair model between species `a` and `b`.
    pub fn pair_model(&self, a: usize, b: usize) -> &PairModel {
        &self.pair_models[a.min(b) * self.config.species.len() + a.max(b)]
    }

    /// The model between species `s` and wall `w`.
    pub fn wall_model(&self, s: usize, w: usize) -> &PairModel {
        &self.wall_models[s * self.walls.len() + w]
    }

    /// The walls, in configuration order.
    pub fn walls(&self) -> &[Wall] {
        &self.walls
    }

    /// The event detector, when the configuration asks for events.
    pub fn events(&self) -> Option<&EventDetector> {
        self.events.as_ref()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::materials;
    use crate::units::kelvin;

    const A: f64 = 2.5e-6;

    /// A periodic cube of `n` × `n` × `n` frictional spheres with rolling friction (the
    /// bench bed's soft polystyrene, 3.6 MPa, μ = 0.5, μ_r = 0.1) on a lattice compressed by
    /// 0.2 % of d (six contacts each), jittered, with pseudo-random velocities of ~1 cm/s
    /// and spins, so that contacts slide, stick, open and close; no walls, no gravity;
    /// with squeeze-film lubrication if `lubricated` (range a/2).
    /// The suggested step (impacts at 5 cm/s) of a configuration.
    fn suggested_dt(cfg: &SimulationConfig) -> f64 {
        let probe = Simulation::new(cfg.clone()).unwrap();
        probe.suggest_timestep(0.05).unwrap().suggested
    }

    fn bed(n: usize, skin: f64, lubricated: bool) -> Simulation {
        let mut ps = materials::get("aps").unwrap();
        ps.mechanical.young = 3.6e6;
        ps.mechanical.restitution = 0.95;
        ps.mechanical.friction = 0.5;
        ps.mechanical.rolling_friction = 0.1;
        let s = 2.0 * A * 0.998;
        let l = n as f64 * s;
        let mut cfg = SimulationConfig {
            medium: WaterConfig::new(kelvin(20.0), 100.0),
            species: vec![Species::hard("ps", 2.0 * A, ps).unwrap()],
            walls: Vec::new(),
            domain: Domain::new(Vec3::zeros(), Vec3::new(l, l, l), [true; 3]).unwrap(),
            interactions: None,
            lubrication: lubricated.then_some(LubricationSpec {
                explicit: false,
                min_gap: 1e-9,
                range: None,
            }),
            flow: None,
            gravity: Vec3::zeros(),
            dt: 1e-12,
            seed: 1,
            skin: Some(skin),
            allow_unstable_dt: false,
            inertia_scale: 1.0,
            events: None,
            brownian: Default::default(),
            wall_mobility: Default::default(),
        };
        cfg.dt = suggested_dt(&cfg);
        let mut sim = Simulation::new(cfg).unwrap();
        let mut x = Vec::new();
        let mut v = Vec::new();
        let mut w = Vec::new();
        let mut k = 0u64;
        // a Weyl sequence in [−1, 1): reproducible, no dependency
        let mut u = || {
            k += 1;
            2.0 * ((k as f64 * 0.618_033_988_749_895) % 1.0) - 1.0
        };
        for i in 0..n {
            for j in 0..n {
                for m in 0..n {
                    let c = Vec3::new(i as f64 + 0.5, j as f64 + 0.5, m as f64 + 0.5) * s;
                    x.push(c + Vec3::new(u(), u(), u()) * 1e-4 * A);
                    v.push(Vec3::new(u(), u(), u()) * 1e-2);
                    w.push(Vec3::new(u(), u(), u()) * 1e-2 / A);
                }
            }
        }
        sim.add_particles(0, &x, Some(&v)).unwrap();
        sim.set_angular_velocities(&w).unwrap();
        sim
    }

    fn state(sim: &Simulation) -> Vec<[u64; 9]> {
        let p = sim.particles();
        (0..p.len())
            .map(|i| {
                let (x, v, w) = (p.x[i], p.v[i], p.w[i]);
                [x.x, x.y, x.z, v.x, v.y, v.z, w.x, w.y, w.z].map(f64::to_bits)
            })
            .collect()
    }

    /// A simulation whose particles have all been deleted steps on, with and without
    /// lubrication, and takes new particles again.
    #[test]
    fn steps_without_particles() {
        for lubricated in [false, true] {
            let mut sim = bed(6, 0.1 * A, lubricated);
            sim.step(2).unwrap();
            let n = sim.particles().len();
            let (lo, hi) = (sim.config().domain.lo, sim.config().domain.hi);
            assert_eq!(sim.delete_in(lo, hi), n);
            sim.step(3).unwrap();
            assert!(sim.particles().is_empty());
            sim.add_particles(0, &[0.5 * (lo + hi)], None).unwrap();
            sim.step(3).unwrap();
            assert_eq!(sim.particles().len(), 1);
        }
    }

    /// Each pair is evaluated once and acts on both partners with opposite forces, so the
    /// total momentum of a closed periodic system only changes by the rounding of the
    /// sums: ≤ 1e-12 of Σ m|v| (a one-sided or mis-signed pair changes it by O(1)).
    /// Tangential springs are really carried: the spring store holds contacts. The same
    /// with lubrication (equal and opposite impulses), serial and parallel force loop.
    #[test]
    fn pair_forces_conserve_momentum() {
        for (n, lubricated) in [(6, false), (6, true), (13, true)] {
            let mut sim = bed(n, 0.1 * A, lubricated);
            let scale: f64 = (0..sim.particles.len())
                .map(|i| sim.particles.mass[i] * sim.particles.v[i].norm())
                .sum();
            let before = sim.particles.momentum();
            sim.step(200).unwrap();
            let drift = (sim.particles.momentum() - before).norm();
            assert!(
                drift <= 1e-12 * scale,
                "n = {n}, lubricated {lubricated}: momentum changed by {drift:e} of {scale:e}"
            );
        }
        let mut sim = bed(6, 0.1 * A, false);
        sim.step(200).unwrap();
        let contacts: u32 = sim.contact_counts().iter().sum();
        assert!(contacts > 0);
        let springs = sim.springs.springs(&sim.neighbors, &sim.particles.id);
        assert!(!springs.is_empty());
        assert!(springs.len() <= contacts as usize / 2);
    }

    /// The forces do not depend on the neighbour lists beyond the pairs in range: a skin so
    /// thin that the lists are rebuilt every few steps (springs carried across each rebuild
    /// by their ids) gives the bit-identical trajectory of a skin that never rebuilds, and
    /// both match with the parallel loop on 2 threads (> `forces::PARALLEL_THRESHOLD`);
    /// with lubrication too (its sweep order does not depend on the lists either).
    #[test]
    fn trajectory_independent_of_rebuilds_and_threads() {
        for lubricated in [false, true] {
            check_rebuilds_and_threads(lubricated);
        }
    }

    fn check_rebuilds_and_threads(lubricated: bool) {
        let run = |threads: usize, skin: f64| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| {
                    let mut sim = bed(13, skin, lubricated);
                    assert!(sim.particles.len() > forces::PARALLEL_THRESHOLD);
                    sim.step(150).unwrap();
                    (state(&sim), sim.neighbors.builds())
                })
        };
        let (thick, thick_builds) = run(1, 0.5 * A);
        let (thin, thin_builds) = run(1, 2e-5 * A);
        assert_eq!(thick_builds, 1);
        assert!(thin_builds > 10, "only {thin_builds} rebuilds");
        assert!(
            thick == thin,
            "the trajectory depends on the neighbour rebuilds"
        );
        let (parallel, _) = run(2, 2e-5 * A);
        assert!(
            thick == parallel,
            "the trajectory depends on the thread count"
        );
    }

    /// The checkpoint lists every pair spring under both partners (key = the other id)
    /// and a simulation restored from it writes the same checkpoint.
    #[test]
    fn checkpoint_histories_round_trip() {
        let mut sim = bed(6, 0.1 * A, false);
        sim.step(50).unwrap();
        let ckpt = sim.checkpoint();
        let entries: usize = ckpt.histories.iter().map(Vec::len).sum();
        let springs = sim.springs.springs(&sim.neighbors, &sim.particles.id);
        assert_eq!(entries, 2 * springs.len());
        for (i, list) in ckpt.histories.iter().enumerate() {
            let id = ckpt.particles.id[i];
            assert!(list.windows(2).all(|w| w[0].key < w[1].key));
            for h in list {
                let k = ckpt.particles.id.iter().position(|&o| o == h.key).unwrap();
                let back = ckpt.histories[k].iter().find(|g| g.key == id).unwrap();
                assert_eq!(back.xi, h.xi);
            }
        }
        let restored = Simulation::from_checkpoint(sim.config.clone(), ckpt.clone()).unwrap();
        assert_eq!(restored.checkpoint(), ckpt);
    }

    /// A checkpoint taken between a deletion and the next step (the stored forces still
    /// hold the deleted particles' pushes) restarts to the uninterrupted trajectory: the
    /// restored run recomputes the forces first, as the original does.
    #[test]
    fn checkpoint_with_forces_pending_restarts_to_the_same_trajectory() {
        let mut sim = bed(6, 0.1 * A, false);
        sim.step(50).unwrap();
        let ids: Vec<u64> = sim.particles.id[..20].to_vec();
        assert_eq!(sim.delete_ids(&ids), 20);
        let ckpt = sim.checkpoint();
        assert!(ckpt.forces_pending);
        let mut restored = Simulation::from_checkpoint(sim.config.clone(), ckpt).unwrap();
        sim.step(30).unwrap();
        restored.step(30).unwrap();
        assert!(!sim.checkpoint().forces_pending);
        assert_eq!(restored.checkpoint(), sim.checkpoint());
    }

    /// Particles whose centre leaves through a face of the open x axis are deleted and
    /// counted per face (and the count survives a checkpoint); one crossing the periodic
    /// y axis wraps and stays. Checked to fail with the removal switched off (the two
    /// leaving particles then stay, outside the domain).
    #[test]
    fn particles_leaving_an_open_face_are_deleted_and_counted() {
        let ps = materials::get("aps").unwrap();
        let mut cfg = SimulationConfig {
            medium: WaterConfig::new(kelvin(20.0), 100.0),
            species: vec![Species::hard("ps", 2.0 * A, ps).unwrap()],
            walls: Vec::new(),
            domain: Domain::new(
                Vec3::zeros(),
                Vec3::new(20.0 * A, 10.0 * A, 10.0 * A),
                [false, true, true],
            )
            .unwrap(),
            interactions: None,
            lubrication: None,
            flow: None,
            gravity: Vec3::zeros(),
            dt: 1e-12,
            seed: 1,
            skin: None,
            allow_unstable_dt: false,
            inertia_scale: 1.0,
            events: None,
            brownian: Default::default(),
            wall_mobility: Default::default(),
        };
        cfg.dt = suggested_dt(&cfg);
        let mut sim = Simulation::new(cfg.clone()).unwrap();
        let speed = 0.1 * A / cfg.dt;
        let x = [
            Vec3::new(19.5 * A, 5.0 * A, 5.0 * A),
            Vec3::new(0.5 * A, 5.0 * A, 5.0 * A),
            Vec3::new(10.0 * A, 9.5 * A, 5.0 * A),
        ];
        let v = [
            Vec3::new(speed, 0.0, 0.0),
            Vec3::new(-speed, 0.0, 0.0),
            Vec3::new(0.0, speed, 0.0),
        ];
        sim.add_particles(0, &x, Some(&v)).unwrap();
        sim.step(40).unwrap();
        assert_eq!(sim.particles().len(), 1);
        assert_eq!(sim.escaped(), [1, 1, 0, 0, 0, 0]);
        assert!(sim.config.domain.contains(&sim.particles().x[0]));
        let back = Simulation::from_checkpoint(cfg, sim.checkpoint()).unwrap();
        assert_eq!(back.escaped(), [1, 1, 0, 0, 0, 0]);
    }
}
