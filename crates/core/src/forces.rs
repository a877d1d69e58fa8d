//! The pair and wall force loops (SPEC §1–§2): Hertz normal contact with damping,
//! tangential spring with history and Coulomb cap, rolling friction, and on top the
//! tabulated colloid forces. The lubricated pairs are collected here
//! ([`crate::lubricated_pairs`]) and integrated implicitly in [`crate::integrate`].
//!
//! Each pair of the neighbour lists' half list is evaluated once (in the canonical frame
//! of the lower id), its spring kept in a flat per-pair store ([`PairSprings`]), and
//! every particle sums its contributions in a fixed order, so the run is identical for
//! any thread count (see [`compute`]; rayon-parallel above a size threshold).
//!
//! This module holds the physics dispatch: the pair models, the evaluation of a pair and
//! of a particle's walls and weight, and [`compute`]. Around it: the spring store
//! (`springs`: [`PairSprings`], [`History`]), the wall cache (`wall_cache`) and the pair
//! loop's scheduling (`schedule`: blocks, tasks and the fixed order of the sums).

mod schedule;
mod springs;
#[cfg(test)]
mod tests;
mod wall_cache;

pub use schedule::{FORCE_BLOCK, force_block};
pub use springs::{History, KeyedSpring, PairSprings, wall_key};

use crate::Vec3;
use crate::colloid::lubrication::Lubrication;
use crate::colloid::table::ForceTable;
use crate::contact::hertz::HertzPair;
use crate::contact::kernel::{ContactForces, ContactKernel, Normal};
use crate::contact::multi_hertz::MultiHertz;
use crate::contact::tangential::contact_velocity;
use crate::domain::Domain;
use crate::lubricated_pairs::{
    DamperMasses, HalfStep, HeldDamper, LubricatedPair, LubricatedPairs, damper_masses,
};
use crate::neighbor::NeighborList;
use crate::particles::ParticleSet;
use crate::walls::{Wall, WallContact};
use schedule::{BlockState, CrossState, Crossing, evaluate_block, in_tasks, pairs_across_blocks};
use springs::{Spring, SpringSlots, find, find_keyed, pair_key};
use wall_cache::WallClearance;

/// Particle count above which the force loop runs in parallel (per-step dispatch costs
/// more than it saves below it).
pub const PARALLEL_THRESHOLD: usize = 2048;

/// Everything a pair (or particle–wall) kind needs.
pub struct PairModel {
    /// Contact law (effective quantities, damping, friction; the normal law of hard spheres).
    pub hertz: HertzPair,
    /// Core–shell normal law of microgels (SPEC §1.4), replacing Hertz's when set.
    pub multi_hertz: Option<MultiHertz>,
    /// Colloid forces, tabulated (None: contact only).
    pub colloid: Option<ForceTable>,
    /// Squeeze-film damper (None: off).
    pub lubrication: Option<Lubrication>,
    /// The constants of `hertz` for the contact loop, computed by [`Self::new`] (the loop
    /// reads these, not `hertz`: build a changed model with [`Self::new`]).
    kernel: ContactKernel,
    /// [`Self::range`], computed by [`Self::new`].
    range: f64,
    /// The damper's masses of the pair kind's two bodies ([`Self::with_damper`]).
    masses: Option<DamperMasses>,
    /// Its pairs at the minimum gap ([`Self::with_damper`]).
    held: Option<HeldDamper>,
}

impl PairModel {
    /// The model of a pair kind whose bodies have the effective moment of inertia
    /// I* = I_a I_b/(I_a + I_b) (`inertia_eff`, kg m²; I_a for a wall).
    pub fn new(
        hertz: HertzPair,
        multi_hertz: Option<MultiHertz>,
        colloid: Option<ForceTable>,
        lubrication: Option<Lubrication>,
        inertia_eff: f64,
    ) -> Self {
        let c = colloid.as_ref().map_or(0.0, ForceTable::cutoff);
        let l = lubrication.as_ref().map_or(0.0, Lubrication::range);
        Self {
            kernel: ContactKernel::new(&hertz, inertia_eff),
            hertz,
            multi_hertz,
            colloid,
            lubrication,
            range: c.max(l),
            masses: None,
            held: None,
        }
    }

    /// The model with the masses of its two bodies, `m_a` and `m_b` (kg; ∞ for a wall),
    /// and the step `dt` (s), so that its lubricated pairs of bodies of these masses need
    /// no division for them, and those at the minimum gap take their damper ready-made.
    pub fn with_damper(mut self, m_a: f64, m_b: f64, dt: f64) -> Self {
        let masses = DamperMasses::new(m_a, m_b);
        self.masses = Some(masses);
        self.held = self.lubrication.as_ref().map(|lub| {
            let at = lub.coefficient_and_inverse(lub.min_gap());
            let (mass, step) = ((masses.inv, masses.m_eff), HalfStep::new(dt));
            let pair = LubricatedPair::new(0, Vec3::zeros(), at, mass, &step);
            HeldDamper { dt, pair }
        });
        self
    }

    /// Largest gap at which the pair interacts, m.
    #[inline]
    pub fn range(&self) -> f64 {
        self.range
    }

    /// The lubricated pair with `other` along `normal` at gap `gap` (m, within the range)
    /// of bodies of masses `m_i`, `m_j` of this kind over the half step `step`.
    #[inline(always)]
    fn lubricated(
        &self,
        lub: &Lubrication,
        (other, normal): (usize, Vec3),
        gap: f64,
        (m_i, m_j): (f64, f64),
        step: &HalfStep,
    ) -> LubricatedPair {
        let (masses, kind) = match &self.masses {
            Some(m) => m.of(m_i, m_j),
            None => (damper_masses(m_i, m_j), false),
        };
        if let Some(held) = &self.held
            && kind
            && gap <= lub.min_gap()
            && held.dt == step.dt
        {
            return LubricatedPair {
                other,
                normal,
                partner_inv_mass: masses.0.1,
                ..held.pair
            };
        }
        LubricatedPair::new(
            other,
            normal,
            lub.coefficient_and_inverse(gap),
            masses,
            step,
        )
    }
}

/// Per-particle outputs of the loop.
#[derive(Clone, Debug, Default)]
pub struct ParticleOutput {
    /// The lubricated pairs of this particle with partners in a later block of the
    /// parallel loop, from its first phase (the second appends them after the block's
    /// own; untouched otherwise).
    later: Vec<LubricatedPair>,
    /// The contacts (overlap > 0) and the largest overlap, m (the ratio's numerator:
    /// dividing once at the end gives the same ratio, division by a positive radius
    /// being monotonic).
    tally: Tally,
    /// Largest overlap of this particle's contacts as a fraction of its radius (a state
    /// far beyond elastic contact means the step is too large).
    pub max_overlap_ratio: f64,
    /// The wall springs of the previous step while the new ones are computed.
    wall_previous: Vec<History>,
    /// Scratch buffer of the wall queries.
    wall_scratch: Vec<WallContact>,
}

impl ParticleOutput {
    /// Number of contacts (overlap > 0) of the last evaluation.
    pub fn contacts(&self) -> u32 {
        self.tally.contacts
    }

    /// Sets [`Self::max_overlap_ratio`] once every contact of a particle of radius
    /// `radius` is recorded, and returns it.
    fn finish(&mut self, radius: f64) -> f64 {
        self.max_overlap_ratio = self.tally.max_overlap / radius;
        self.max_overlap_ratio
    }
}

/// What the loop reads.
pub struct ForceContext<'a> {
    /// Box and periodicity.
    pub domain: &'a Domain,
    /// Neighbours (built for the current particle order and count).
    pub neighbors: &'a NeighborList,
    /// Pair models, `pair_models[sa * n_species + sb]`.
    pub pair_models: &'a [PairModel],
    /// Wall models, `wall_models[species * n_walls + wall]`.
    pub wall_models: &'a [PairModel],
    /// Walls.
    pub walls: &'a [Wall],
    /// Number of species.
    pub n_species: usize,
    /// Largest [`PairModel::range`] of the pair models, m.
    pub range: f64,
    /// Time step, s.
    pub dt: f64,
    /// Gravity g, m/s²: each particle also gets its buoyant weight (m − ρ_f V) g.
    pub gravity: Vec3,
    /// Density ρ_f of the medium, kg/m³ (buoyancy).
    pub fluid_density: f64,
    /// Inertia scale S: a particle's stored mass is S m, its weight m g.
    pub inertia_scale: f64,
}

/// Contacts of a particle: counted in [`ParticleOutput`], and in a compact per-particle
/// array by the pair loop.
#[derive(Clone, Copy, Debug, Default)]
struct Tally {
    /// Number of contacts.
    contacts: u32,
    /// Largest overlap, m.
    max_overlap: f64,
}

impl Tally {
    /// Counts a contact of overlap `overlap` (m; none when ≤ 0).
    #[inline(always)]
    fn record(&mut self, overlap: f64) {
        if overlap > 0.0 {
            self.contacts += 1;
            self.max_overlap = self.max_overlap.max(overlap);
        }
    }
}

/// What a pair contributes, in its slot of the half list.
#[derive(Clone, Copy, Debug, Default)]
struct PairOutput {
    /// Force on the first (lower-index) particle, N; −that on the second.
    force: Vec3,
    /// Torque on the first particle, N m.
    torque_first: Vec3,
    /// Torque on the second particle, N m.
    torque_second: Vec3,
    /// Overlap when in contact, m; 0 otherwise.
    overlap: f64,
}

/// Contact of two bodies seen from body `a` (canonical order): unit normal `n` from a to
/// b, `gap` < 0, velocities, angular velocities, radii (b: ∞ for a wall), spring `xi`.
/// The normal part is the Hertz law of the model's kernel (SPEC §1.1), or for microgels
/// the multi-Hertz force F(r) and stiffness at centre distance r = contact distance −
/// overlap with Hertz-type damping ([`Normal::damped`], SPEC §1.4).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn contact_force(
    model: &PairModel,
    n: &Vec3,
    gap: f64,
    (va, vb): (&Vec3, &Vec3),
    (wa, wb): (&Vec3, &Vec3),
    (ra, rb): (f64, f64),
    xi: &mut Vec3,
    dt: f64,
) -> ContactForces {
    let overlap = -gap;
    let arm_a = ra - 0.5 * overlap;
    let arm_b = if rb.is_finite() {
        rb - 0.5 * overlap
    } else {
        0.0
    };
    let (approach, v_t) = contact_velocity(va, vb, wa, wb, arm_a, arm_b, n);
    let normal = match &model.multi_hertz {
        None => model.kernel.hertz(overlap, approach),
        Some(mh) => {
            // centre distance at touching shells: a_a + a_b, or a for a wall
            let contact_distance = if rb.is_finite() { ra + rb } else { ra };
            // the multi-Hertz force F(r) and stiffness dF/d(−r) at centre distance r
            let r = contact_distance - overlap;
            Normal::damped(&model.hertz, mh.force(r), mh.stiffness(r), approach)
        }
    };
    model.kernel.friction(&normal, n, &v_t, &(wa - wb), xi, dt)
}

/// What the pair loop needs of the box and the interaction reach, set once per evaluation.
#[derive(Clone, Copy, Debug)]
struct Near {
    /// Box length along each periodic axis, 0 along the others.
    length: [f64; 3],
    /// Half of it, ∞ along non-periodic axes.
    half: [f64; 3],
    /// (2 a_max + largest range)² with a margin of 1e-9 relative, m²: no pair beyond
    /// interacts.
    reach2: f64,
    /// The half step of the lubricated pairs.
    step: HalfStep,
}

impl Near {
    fn new(ctx: &ForceContext<'_>, p: &ParticleSet) -> Self {
        let (lo, hi, periodic) = (ctx.domain.lo, ctx.domain.hi, ctx.domain.periodic);
        let length = std::array::from_fn(|k| if periodic[k] { hi[k] - lo[k] } else { 0.0 });
        let half = std::array::from_fn(|k| {
            if periodic[k] {
                0.5 * (hi[k] - lo[k])
            } else {
                f64::INFINITY
            }
        });
        let a_max = p.radius.iter().copied().fold(0.0, f64::max);
        let reach = 2.0 * a_max + ctx.range;
        Self {
            length,
            half,
            reach2: reach * reach * (1.0 + 1e-9),
            step: HalfStep::new(ctx.dt),
        }
    }

    /// The nearest periodic image of the separation `d` of two wrapped positions (each
    /// component within one box length): the same values as [`Domain::minimum_image`],
    /// with one branch-free shift per axis (x − L·1, x − L·0 = x and x − L·(−1) = x + L
    /// are exact).
    #[inline(always)]
    fn image(&self, mut d: Vec3) -> Vec3 {
        for k in 0..3 {
            let shift = f64::from(u8::from(d[k] > self.half[k]))
                - f64::from(u8::from(d[k] < -self.half[k]));
            d[k] -= self.length[k] * shift;
        }
        d
    }
}

/// What the pair loop holds of particle i over its row of the upper list: its position
/// and whether the row needs no minimum image ([`NeighborList::plain_row`]: the separation
/// of a row far from the periodic faces is its own minimum image, the image would
/// subtract exact zeros).
#[derive(Clone, Copy)]
struct Row {
    i: usize,
    x: Vec3,
    plain: bool,
    /// Radius (m), mass (kg) and id of particle i.
    radius: f64,
    mass: f64,
    id: u64,
}

impl Row {
    #[inline(always)]
    fn new(i: usize, p: &ParticleSet, ctx: &ForceContext<'_>) -> Self {
        Self {
            i,
            x: p.x[i],
            plain: ctx.neighbors.plain_row(i),
            radius: p.radius[i],
            mass: p.mass[i],
            id: p.id[i],
        }
    }

    /// The separation x_j − x_i to the partner at `x_j` and its squared length; None for
    /// a skin entry beyond every interaction (the cheap test on positions alone, which
    /// most entries of the list fail; [`pair_geometry`] decides exactly).
    #[inline(always)]
    fn separation(&self, x_j: &Vec3, near: &Near) -> Option<(Vec3, f64)> {
        let raw = x_j - self.x;
        let d = if self.plain { raw } else { near.image(raw) };
        let r2 = d.norm_squared();
        if r2 > near.reach2 {
            None
        } else {
            Some((d, r2))
        }
    }
}

/// Unit normal from i to j, gap (m) and model of the pair (i = row.i, j) of i's upper
/// list at separation `d` (squared length `r2`, from [`Row::separation`]); None when the
/// pair is out of range (as every force of it: the one test of [`compute`] and
/// [`lubricated_pairs`]).
#[inline(always)]
fn pair_geometry<'c>(
    (row, j): (&Row, usize),
    (d, r2): (Vec3, f64),
    p: &ParticleSet,
    ctx: &ForceContext<'c>,
) -> Option<(Vec3, f64, &'c PairModel)> {
    let r = r2.sqrt();
    let gap = r - row.radius - p.radius[j];
    let model = if ctx.n_species == 1 {
        &ctx.pair_models[0]
    } else {
        let (si, sj) = (p.species[row.i] as usize, p.species[j] as usize);
        let (lo, hi) = if si <= sj { (si, sj) } else { (sj, si) };
        &ctx.pair_models[lo * ctx.n_species + hi]
    };
    if gap > model.range() || r == 0.0 {
        return None;
    }
    // one division
    Some((d * (1.0 / r), gap, model))
}

/// The lubricated pair (i = row.i, j) at unit normal `n_ij` and gap `gap`, if in range.
#[inline(always)]
fn lubricated_pair(
    (row, j): (&Row, usize),
    p: &ParticleSet,
    model: &PairModel,
    (n_ij, gap): (Vec3, f64),
    step: &HalfStep,
) -> Option<LubricatedPair> {
    let lub = model.lubrication.as_ref()?;
    if gap > lub.range() {
        return None;
    }
    Some(model.lubricated(lub, (j, n_ij), gap, (row.mass, p.mass[j]), step))
}

/// The lubricated pair of particle `i` with a wall contact `c` in range of `model`, over
/// the half step `step`.
#[inline(always)]
fn lubricated_wall(
    i: usize,
    p: &ParticleSet,
    model: &PairModel,
    c: &WallContact,
    step: &HalfStep,
) -> Option<LubricatedPair> {
    let lub = model.lubrication.as_ref()?;
    let gap = c.distance - p.radius[i];
    (gap <= lub.range()).then(|| {
        let masses = (p.mass[i], f64::INFINITY);
        model.lubricated(lub, (usize::MAX, c.normal), gap, masses, step)
    })
}

/// Evaluates the pair (row.i, j > row.i) of the half list: contact (in the canonical frame
/// of the lower id, so that the spring is frame-independent) and colloid forces, with the
/// spring `xi` of its slot updated in place (or taken from `pending` on new lists), and
/// the lubricated pair appended to `lubricated`. None when the pair has no force to
/// scatter: out of range, or in range of the damper alone (apart in the damper's range
/// beyond the colloid table's cut-off, most lubricated pairs of a dense bed).
#[inline(always)]
fn pair_forces(
    (row, j): (&Row, usize),
    p: &ParticleSet,
    (ctx, near): (&ForceContext<'_>, &Near),
    mut xi: Spring<'_>,
    pending: Option<&[KeyedSpring]>,
    lubricated: &mut Vec<LubricatedPair>,
) -> Option<PairOutput> {
    let i = row.i;
    let Some((n_ij, gap, model)) = row
        .separation(&p.x[j], near)
        .and_then(|d| pair_geometry((row, j), d, p, ctx))
    else {
        xi.release();
        return None;
    };
    if let Some(lp) = lubricated_pair((row, j), p, model, (n_ij, gap), &near.step) {
        lubricated.push(lp);
    }
    let colloid = model.colloid.as_ref().filter(|table| gap <= table.cutoff());
    if gap >= 0.0 && colloid.is_none() {
        xi.release();
        return None;
    }
    // canonical frame: a = lower id
    let i_is_a = row.id < p.id[j];
    let (a, b) = if i_is_a { (i, j) } else { (j, i) };
    let sign = if i_is_a { 1.0 } else { -1.0 };
    let n_ab = sign * n_ij;
    let mut f_a = Vec3::zeros();
    if let Some(table) = colloid {
        f_a -= table.force(gap) * n_ab;
    }
    let mut out = PairOutput::default();
    if gap < 0.0 {
        let mut spring = match pending {
            None => xi.get(),
            Some(list) => find_keyed(list, pair_key(row.id, p.id[j])),
        };
        let c = contact_force(
            model,
            &n_ab,
            gap,
            (&p.v[a], &p.v[b]),
            (&p.w[a], &p.w[b]),
            (p.radius[a], p.radius[b]),
            &mut spring,
            ctx.dt,
        );
        xi.set(spring);
        f_a += c.force;
        // torque on k: arm_k n_ab × F_t,a + sign_k M_r,a (SPEC §1.2–1.3)
        let m = n_ab.cross(&c.tangential);
        let m_r = sign * c.rolling;
        out.torque_first = (row.radius + 0.5 * gap) * m + m_r;
        out.torque_second = (p.radius[j] + 0.5 * gap) * m - m_r;
        out.overlap = -gap;
    } else {
        xi.release();
    }
    out.force = sign * f_a;
    Some(out)
}

/// Adds the wall forces and torques of particle `i` (wall springs `springs`, replaced by
/// this step's) and its buoyant weight to `force`, `torque`, one contribution at a time;
/// its lubricated wall pairs (over the half step `step`) are appended to `lubricated`.
/// (`inline`: its one caller, [`schedule`]'s block sweep, is in another codegen unit; left
/// out of line it cost the loop 2 % more instructions.)
#[inline]
fn wall_and_body_forces(
    i: usize,
    p: &ParticleSet,
    (ctx, step): (&ForceContext<'_>, &HalfStep),
    out: (&mut ParticleOutput, &mut Vec<LubricatedPair>),
    springs: &mut Vec<History>,
    (force, torque): (&mut Vec3, &mut Vec3),
    clearance: &WallClearance,
) {
    let near = if ctx.walls.is_empty() {
        Some(&[][..])
    } else {
        clearance.walls_in_reach(i, &p.x[i])
    };
    if near.is_some_and(<[u32]>::is_empty) {
        // no wall in reach, hence no wall spring
        springs.clear();
    } else {
        wall_forces(i, p, (ctx, step), out, springs, (force, torque), near);
    }
    if ctx.gravity != Vec3::zeros() {
        let volume = 4.0 / 3.0 * std::f64::consts::PI * p.radius[i].powi(3);
        *force += (p.mass[i] / ctx.inertia_scale - ctx.fluid_density * volume) * ctx.gravity;
    }
}

/// The wall part of [`wall_and_body_forces`], over the walls `near` (ascending; None:
/// every wall) — the others are out of reach and contribute nothing.
fn wall_forces(
    i: usize,
    p: &ParticleSet,
    (ctx, step): (&ForceContext<'_>, &HalfStep),
    (out, lubricated): (&mut ParticleOutput, &mut Vec<LubricatedPair>),
    springs: &mut Vec<History>,
    (force, torque): (&mut Vec3, &mut Vec3),
    near: Option<&[u32]>,
) {
    std::mem::swap(springs, &mut out.wall_previous);
    springs.clear();
    let mut one = |w: usize| {
        let out = (&mut *out, &mut *lubricated);
        wall_contacts((i, w), p, (ctx, step), out, springs, (force, torque));
    };
    match near {
        Some(near) => near.iter().for_each(|&w| one(w as usize)),
        None => (0..ctx.walls.len()).for_each(one),
    }
}

/// The contacts of particle `i` with wall `w`: forces and torques added, springs pushed
/// (from `out.wall_previous`), lubricated pairs (over the half step `step`) appended to
/// `lubricated`.
fn wall_contacts(
    (i, w): (usize, usize),
    p: &ParticleSet,
    (ctx, step): (&ForceContext<'_>, &HalfStep),
    (out, lubricated): (&mut ParticleOutput, &mut Vec<LubricatedPair>),
    springs: &mut Vec<History>,
    (force, torque): (&mut Vec3, &mut Vec3),
) {
    let model = &ctx.wall_models[p.species[i] as usize * ctx.walls.len() + w];
    let reach = p.radius[i] + model.range().max(0.0);
    ctx.walls[w].contacts(&p.x[i], reach, &mut out.wall_scratch);
    for (k, c) in out.wall_scratch.iter().enumerate() {
        let gap = c.distance - p.radius[i];
        let n = c.normal;
        if let Some(table) = &model.colloid {
            *force -= table.force(gap) * n;
        }
        if gap < 0.0 {
            out.tally.record(-gap);
            let key = wall_key(w, k);
            let mut xi = find(&out.wall_previous, key);
            let zero = Vec3::zeros();
            let c = contact_force(
                model,
                &n,
                gap,
                (&p.v[i], &zero),
                (&p.w[i], &zero),
                (p.radius[i], f64::INFINITY),
                &mut xi,
                ctx.dt,
            );
            *force += c.force;
            // keys grow with (wall, contact): the list stays sorted
            springs.push(History { key, xi });
            *torque += (p.radius[i] + 0.5 * gap) * n.cross(&c.tangential) + c.rolling;
        }
        if let Some(lp) = lubricated_wall(i, p, model, c, step) {
            lubricated.push(lp);
        }
    }
}

/// Computes contact, colloid and wall forces, torques and buoyant weights of every
/// particle into `p.f`, `p.t` (overwritten), the per-particle outputs and the lubricated
/// pairs `lubricated`, and advances the pair springs `springs` and the wall springs
/// `wall_springs` (one list per particle).
///
/// Each pair of the half list is evaluated once, and every particle sums its
/// contributions in one fixed order: its pairs in ascending partner index (partners below
/// it, then above it), then its walls one by one, then its weight. The serial loop sweeps
/// the particles in index order and scatters each pair to both partners ([`evaluate_block`]
/// on one block of every particle). The parallel loop cuts the particles into blocks of
/// [`force_block`] particles: first the pairs across blocks, in parallel, each into its slot; then
/// the blocks in parallel, each sweeping its particles in index order, scattering its
/// own pairs and adding a pair across blocks where the sweep over all particles would have
/// met it (first the partners in earlier blocks, whose owners come before the block, then
/// the pairs within the block, then the partners in later blocks). Both give every
/// particle the same sequence of additions, so the forces are bit-identical for any
/// thread count. A pair out of range contributes nothing: both loops skip it.
///
/// Returns the largest [`ParticleOutput::max_overlap_ratio`].
pub fn compute(
    p: &mut ParticleSet,
    ctx: &ForceContext<'_>,
    springs: &mut PairSprings,
    (outputs, lubricated): (&mut [ParticleOutput], &mut LubricatedPairs),
    wall_springs: &mut [Vec<History>],
) -> f64 {
    let n = p.len();
    debug_assert_eq!(ctx.neighbors.len(), n);
    let half = ctx.neighbors.half_offsets();
    let nslots = half[n] as usize;
    let PairSprings {
        xi,
        engaged,
        layout,
        pending,
        buffer,
        active,
        tally,
        clearance,
    } = springs;
    let fresh = *layout != Some(ctx.neighbors.generation());
    if fresh {
        xi.clear();
        xi.resize(nslots, Vec3::zeros());
        engaged.clear();
        engaged.resize(nslots, false);
    }
    let pending_ref = fresh.then_some(&pending[..]);
    let mut f = std::mem::take(&mut p.f);
    let mut t = std::mem::take(&mut p.t);
    let state: &ParticleSet = p;
    let near = Near::new(ctx, state);
    if !ctx.walls.is_empty() && (fresh || !clearance.covers(n)) {
        clearance.refresh(state, ctx);
    }
    let clearance: &WallClearance = clearance;
    tally.resize(n, Tally::default());
    let threads = rayon::current_num_threads();
    let parallel = n >= PARALLEL_THRESHOLD && threads > 1;
    let block = force_block(n, threads);
    lubricated.prepare(n, if parallel { block } else { n });
    let crossing = if parallel {
        buffer.resize(nslots, PairOutput::default());
        active.resize(nslots, false);
        let across = CrossState {
            xi: SpringSlots {
                xi: &mut xi[..nslots],
                engaged: &mut engaged[..nslots],
            },
            slots: &mut buffer[..nslots],
            active: &mut active[..nslots],
            outputs: &mut outputs[..n],
        };
        let phase =
            |range, s| pairs_across_blocks(range, s, state, (ctx, &near), pending_ref, block);
        // the same task tree as the blocks below, so that a block's two phases tend to run
        // on the same thread (the slots and springs it writes stay in that core's cache)
        in_tasks((0, n), block, half, across, &phase, |(), ()| ());
        Some(Crossing {
            block,
            slots: &buffer[..nslots],
            active: &active[..nslots],
        })
    } else {
        None
    };
    let blocks = BlockState {
        f: &mut f[..n],
        t: &mut t[..n],
        tally: &mut tally[..n],
        outputs: &mut outputs[..n],
        walls: &mut wall_springs[..n],
        xi: SpringSlots {
            xi: &mut xi[..nslots],
            engaged: &mut engaged[..nslots],
        },
        lubricated: lubricated.writers(),
    };
    let evaluate = |range, s| {
        evaluate_block(
            range,
            s,
            state,
            (ctx, &near),
            (pending_ref, crossing),
            clearance,
        )
    };
    let worst = if parallel {
        in_tasks((0, n), block, half, blocks, &evaluate, f64::max)
    } else {
        evaluate((0, n), blocks)
    };
    if fresh {
        pending.clear();
        *layout = Some(ctx.neighbors.generation());
    }
    p.f = f;
    p.t = t;
    worst
}

/// Recomputes the lubricated pairs of every particle into `lubricated` exactly as the last
/// [`compute`] at the same positions listed them (same pairs, order, values and blocks),
/// without evaluating any force: after a restart, for the first implicit lubrication
/// sweep, which uses the pairs of the force evaluation that precedes the checkpoint.
pub fn lubricated_pairs(p: &ParticleSet, ctx: &ForceContext<'_>, lubricated: &mut LubricatedPairs) {
    let near = Near::new(ctx, p);
    let n = p.len();
    lubricated.prepare(n, n);
    let mut group = lubricated.writers().group();
    let mut contacts = Vec::new();
    for i in 0..n {
        let start = group.start();
        let row = Row::new(i, p, ctx);
        for &j in ctx.neighbors.upper_neighbors(i) {
            let j = j as usize;
            if let Some(d) = row.separation(&p.x[j], &near)
                && let Some((n_ij, gap, model)) = pair_geometry((&row, j), d, p, ctx)
                && let Some(lp) = lubricated_pair((&row, j), p, model, (n_ij, gap), &near.step)
            {
                group.list.push(lp);
            }
        }
        group.end_pairs((i, i), start);
        let si = p.species[i] as usize;
        for (w, wall) in ctx.walls.iter().enumerate() {
            let model = &ctx.wall_models[si * ctx.walls.len() + w];
            let reach = p.radius[i] + model.range().max(0.0);
            wall.contacts(&p.x[i], reach, &mut contacts);
            for c in &contacts {
                if let Some(lp) = lubricated_wall(i, p, model, c, &near.step) {
                    group.list.push(lp);
                }
            }
        }
        group.close(i, p.mass[i]);
    }
}
