//! The pair and wall force loops (SPEC §1–§2): Hertz normal contact with damping,
//! tangential spring with history and Coulomb cap, rolling friction, and on top the
//! tabulated colloid forces. The lubricated pairs are collected here
//! ([`crate::lubricated_pairs`]) and integrated implicitly in [`crate::integrate`].
//!
//! Each pair of the neighbour lists' half list is evaluated once (in the canonical frame
//! of the lower id), its spring kept in a flat per-pair store ([`PairSprings`]), and
//! every particle sums its contributions in a fixed order, so the run is identical for
//! any thread count (see [`compute`]; rayon-parallel above a size threshold).

use crate::Vec3;
use crate::colloid::lubrication::Lubrication;
use crate::colloid::table::ForceTable;
use crate::contact::hertz::{HertzPair, damping_coefficient};
use crate::contact::kernel::{ContactForces, ContactKernel, Normal};
use crate::contact::multi_hertz::MultiHertz;
use crate::contact::tangential::contact_velocity;
use crate::domain::Domain;
use crate::lubricated_pairs::{
    DamperMasses, HalfStep, HeldDamper, LubricatedPair, LubricatedPairs, PairWriters, damper_masses,
};
use crate::neighbor::NeighborList;
use crate::particles::ParticleSet;
use crate::walls::{Wall, WallContact};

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

/// One stored tangential spring.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct History {
    /// Partner key: the other particle's id, or [`wall_key`] for a wall contact.
    pub key: u64,
    /// Spring ξ in the canonical frame, m.
    pub xi: Vec3,
}

/// Key of the k-th contact of wall `wall` in a history list.
pub fn wall_key(wall: usize, k: usize) -> u64 {
    (1 << 63) | ((wall as u64) << 8) | k as u64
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
}

/// An id-keyed spring: (lower id, higher id, ξ in the frame of the lower id).
pub type KeyedSpring = (u64, u64, Vec3);

/// The tangential springs ξ of the particle pairs (SPEC §1.2 history), one per slot of the
/// neighbour lists' half list ([`NeighborList::half_offsets`]), updated in place by the
/// pair that owns the slot; zero while a pair is not in contact. When the lists are
/// rebuilt or the particles reordered, inserted or deleted, [`Self::stash`] first moves
/// the non-zero springs to a list keyed by the ids of the two particles; the next force
/// evaluation, on the new lists, picks each contact's spring from it (a merge by
/// (id, id) across rebuilds). Also holds the other state that follows the lists: the
/// buffers of the parallel pass and which particles are clear of every wall.
#[derive(Clone, Debug, Default)]
pub struct PairSprings {
    /// ξ per pair slot (frame of the lower id), m.
    xi: Vec<Vec3>,
    /// Per pair slot: whether ξ may be non-zero (false: it is zero), see [`Spring`].
    engaged: Vec<bool>,
    /// Generation of the neighbour lists whose slots `xi` follows (None: see `pending`).
    layout: Option<u64>,
    /// Springs waiting for the next lists, sorted by (lower id, higher id).
    pending: Vec<KeyedSpring>,
    /// Per-pair results of the parallel loop's pairs across blocks ([`force_block`]),
    /// slot-aligned with the half list (valid for those pairs, where `active`).
    buffer: Vec<PairOutput>,
    /// Whether the pair of a slot across blocks is in range (a compact array, so that the
    /// many skin entries cost one byte each instead of a zero [`PairOutput`]).
    active: Vec<bool>,
    /// Per-particle contact counts of the loop (compact: scattered to both partners).
    tally: Vec<Tally>,
    /// Which particles are out of reach of every wall, refreshed with the lists.
    clearance: WallClearance,
}

/// Which walls each particle can reach, so that the wall queries can be skipped or
/// limited: at a refresh, each particle's position x₀, the walls within its reach plus a
/// margin m (reach = radius + the model's range), and its slack s = min over their
/// contacts of (distance − reach) (s = m when none is that close). The distance to a
/// fixed surface changes by at most the displacement, so a particle with |x − x₀| < s is
/// out of reach of every wall, and one with |x − x₀| < m out of reach of every wall but
/// those listed (a wrap through a periodic side is a displacement of a box length: every
/// wall is queried).
#[derive(Clone, Debug, Default)]
struct WallClearance {
    /// Positions at the refresh, m.
    origin: Vec<Vec3>,
    /// s² (0: never skip), m².
    slack2: Vec<f64>,
    /// m², m².
    margin2: f64,
    /// `near[offsets[i]..offsets[i + 1]]`: the walls within reach + m of particle i at the
    /// refresh, ascending.
    offsets: Vec<u32>,
    near: Vec<u32>,
    /// Scratch buffer of the wall queries.
    scratch: Vec<WallContact>,
}

impl WallClearance {
    /// Recomputes the walls within reach and the slacks of every particle (margin:
    /// `ctx.neighbors.skin()`).
    fn refresh(&mut self, p: &ParticleSet, ctx: &ForceContext<'_>) {
        let margin = ctx.neighbors.skin();
        self.margin2 = margin * margin;
        self.origin.clear();
        self.origin.extend_from_slice(&p.x);
        self.slack2.clear();
        self.offsets.clear();
        self.offsets.push(0);
        self.near.clear();
        for i in 0..p.len() {
            let si = p.species[i] as usize;
            let mut slack = margin;
            for (w, wall) in ctx.walls.iter().enumerate() {
                let model = &ctx.wall_models[si * ctx.walls.len() + w];
                let reach = p.radius[i] + model.range().max(0.0);
                wall.contacts(&p.x[i], reach + margin, &mut self.scratch);
                if !self.scratch.is_empty() {
                    self.near.push(w as u32);
                }
                for c in &self.scratch {
                    slack = slack.min(c.distance - reach);
                }
            }
            self.slack2
                .push(if slack > 0.0 { slack * slack } else { 0.0 });
            self.offsets.push(self.near.len() as u32);
        }
    }

    /// The walls particle `i` at `x` may reach: Some(none) within its slack of where it
    /// was at the refresh, Some(those listed then, ascending) within the margin, else None
    /// (every wall).
    #[inline(always)]
    fn walls_in_reach(&self, i: usize, x: &Vec3) -> Option<&[u32]> {
        let moved2 = (x - self.origin[i]).norm_squared();
        if moved2 < self.slack2[i] {
            Some(&[])
        } else {
            (moved2 < self.margin2)
                .then(|| &self.near[self.offsets[i] as usize..self.offsets[i + 1] as usize])
        }
    }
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

fn pair_key(a: u64, b: u64) -> (u64, u64) {
    if a < b { (a, b) } else { (b, a) }
}

impl PairSprings {
    /// Moves the springs from the slots of `neighbors` (indices as in `ids`, the particle
    /// ids of that build) to the id-keyed list. Call it before the lists are rebuilt or
    /// invalidated and before particles are reordered, inserted or deleted; a second call
    /// before the next force evaluation does nothing.
    pub fn stash(&mut self, neighbors: &NeighborList, ids: &[u64]) {
        if self.layout != Some(neighbors.generation()) {
            return;
        }
        let half = neighbors.half_offsets();
        for i in 0..neighbors.len() {
            let first = half[i] as usize;
            for (k, &j) in neighbors.upper_neighbors(i).iter().enumerate() {
                let xi = self.xi[first + k];
                if xi != Vec3::zeros() {
                    let (a, b) = pair_key(ids[i], ids[j as usize]);
                    self.pending.push((a, b, xi));
                }
            }
        }
        self.pending.sort_unstable_by_key(|&(a, b, _)| (a, b));
        self.layout = None;
    }

    /// Replaces every spring by `springs` (any order; a pair listed twice must carry the
    /// same spring): e.g. from a checkpoint.
    pub fn set(&mut self, mut springs: Vec<KeyedSpring>) {
        springs.sort_unstable_by_key(|&(a, b, _)| (a, b));
        springs.dedup_by_key(|&mut (a, b, _)| (a, b));
        self.pending = springs;
        self.layout = None;
        self.xi.clear();
        self.engaged.clear();
    }

    /// The non-zero springs as (lower id, higher id, ξ), for particles with ids `ids`
    /// (indices as in the last build of `neighbors`).
    pub fn springs(&self, neighbors: &NeighborList, ids: &[u64]) -> Vec<KeyedSpring> {
        if self.layout != Some(neighbors.generation()) {
            return self.pending.clone();
        }
        let half = neighbors.half_offsets();
        let mut out = Vec::new();
        for i in 0..neighbors.len() {
            let first = half[i] as usize;
            for (k, &j) in neighbors.upper_neighbors(i).iter().enumerate() {
                let xi = self.xi[first + k];
                if xi != Vec3::zeros() {
                    let (a, b) = pair_key(ids[i], ids[j as usize]);
                    out.push((a, b, xi));
                }
            }
        }
        out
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

fn find(history: &[History], key: u64) -> Vec3 {
    match history.binary_search_by_key(&key, |h| h.key) {
        Ok(k) => history[k].xi,
        Err(_) => Vec3::zeros(),
    }
}

/// Normal force and tangential coefficients of a microgel contact (SPEC §1.4): the
/// multi-Hertz force F(r) at centre distance r = contact distance − overlap, Hertz-type
/// damping γ_n = −2√(5/6) β √(S m*) and tangential stiffness k_t = S · 4G*/Y* with
/// S = dF/d(−r) the stiffness of the active terms (for one Hertz term these are exactly
/// SPEC §1.1–1.2's S_n and S_t = 8G*√(R*δ)).
fn multi_hertz_contact(
    model: &PairModel,
    mh: &MultiHertz,
    contact_distance: f64,
    overlap: f64,
    approach: f64,
) -> Normal {
    let h = &model.hertz;
    let r = contact_distance - overlap;
    let elastic = mh.force(r);
    let stiffness = mh.stiffness(r);
    let gamma = damping_coefficient(h.beta, stiffness, h.m_eff);
    let k_t = stiffness * 4.0 * h.g_eff / h.y_eff;
    let gamma_t = damping_coefficient(h.beta, k_t, h.m_eff);
    Normal {
        total: elastic + gamma * approach,
        elastic,
        k_t,
        gamma_t,
    }
}

/// Contact of two bodies seen from body `a` (canonical order): unit normal `n` from a to
/// b, `gap` < 0, velocities, angular velocities, radii (b: ∞ for a wall), spring `xi`.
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
            multi_hertz_contact(model, mh, contact_distance, overlap, approach)
        }
    };
    model.kernel.friction(&normal, n, &v_t, &(wa - wb), xi, dt)
}

fn find_keyed(springs: &[KeyedSpring], key: (u64, u64)) -> Vec3 {
    match springs.binary_search_by_key(&key, |&(a, b, _)| (a, b)) {
        Ok(k) => springs[k].2,
        Err(_) => Vec3::zeros(),
    }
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

/// A pair slot's spring ξ and whether it may be non-zero (false: ξ = 0). Most slots are
/// skin entries or pairs apart, whose springs are zero: releasing them reads a byte
/// instead of ξ's 24 (the load the pair loop waited on most), and writes nothing (not
/// dirtying their cache lines saves the memory traffic of writing them back).
struct Spring<'a> {
    xi: &'a mut Vec3,
    engaged: &'a mut bool,
}

impl Spring<'_> {
    /// ξ (m).
    #[inline(always)]
    fn get(&self) -> Vec3 {
        if *self.engaged {
            *self.xi
        } else {
            Vec3::zeros()
        }
    }

    /// Sets ξ (m) of a pair in contact.
    #[inline(always)]
    fn set(&mut self, xi: Vec3) {
        *self.xi = xi;
        *self.engaged = true;
    }

    /// Zeroes the spring of a pair out of contact.
    #[inline(always)]
    fn release(&mut self) {
        if *self.engaged {
            *self.xi = Vec3::zeros();
            *self.engaged = false;
        }
    }
}

/// The springs of a range of pair slots.
struct SpringSlots<'a> {
    xi: &'a mut [Vec3],
    engaged: &'a mut [bool],
}

impl<'a> SpringSlots<'a> {
    fn split_at(self, slots: usize) -> (Self, Self) {
        let (xi, xi_rest) = self.xi.split_at_mut(slots);
        let (engaged, engaged_rest) = self.engaged.split_at_mut(slots);
        (
            Self { xi, engaged },
            Self {
                xi: xi_rest,
                engaged: engaged_rest,
            },
        )
    }

    /// The spring of slot `s`.
    #[inline(always)]
    fn slot(&mut self, s: usize) -> Spring<'_> {
        Spring {
            xi: &mut self.xi[s],
            engaged: &mut self.engaged[s],
        }
    }

    /// The springs of the slots `range`, in order.
    #[inline(always)]
    fn slots(&mut self, range: std::ops::Range<usize>) -> impl Iterator<Item = Spring<'_>> {
        let (xi, engaged) = (&mut self.xi[range.clone()], &mut self.engaged[range]);
        xi.iter_mut()
            .zip(engaged)
            .map(|(xi, engaged)| Spring { xi, engaged })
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
        *force += (p.mass[i] - ctx.fluid_density * volume) * ctx.gravity;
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

/// Rows ahead of the sweep whose partners' data [`prefetch`] asks for: while particle i's
/// pairs are evaluated, the positions, velocities, angular velocities, radii, ids,
/// forces, torques and tallies of particle i + 4's partners are fetched. Most partners
/// are near in index (Morton order), but some lie across a boundary of the curve: with
/// 200k particles their data no longer stays in cache, and those loads were the hottest
/// instructions of the loop (one thread, ns per particle-step at 10k / 200k: 157 / 230
/// before, 161 / 175 after).
const AHEAD: usize = 4;

/// Index distance within which a partner's data is taken to be in cache already (the
/// sweep's recent rows and their partners: 64 particles hold about 10 kB of the arrays
/// [`prefetch`] would fetch), so that only the partners farther along the curve are
/// prefetched, and a row without any costs one comparison. A trade measured in paired
/// runs (`benches/paired_runs.sh`): 256 gave 7 % fewer instructions than prefetching every
/// partner on the 10k bed, but 2.6 % more time at 200k, where nearer partners miss too;
/// 64 against 256: 4–5 % less time at 200k (eight rounds), 1.3 % more instructions and
/// no measurable time at 10k.
const NEAR_INDEX: usize = 64;

/// Asks the cache for element `k` of `slice` (no effect on any value; nothing when `k`
/// is out of bounds or on other architectures).
#[inline(always)]
fn prefetch<T>(slice: &[T], k: usize) {
    #[cfg(target_arch = "x86_64")]
    if let Some(x) = slice.get(k) {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        // SAFETY: a prefetch has no architectural effect and never faults; the address is
        // that of an element in bounds.
        unsafe { _mm_prefetch::<_MM_HINT_T0>((x as *const T).cast::<i8>()) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (slice, k);
}

/// Granularity of the blocks of the parallel pair loop ([`force_block`]).
const CHUNK: usize = 256;

/// Fewest particles per block of the parallel pair loop ([`force_block`]).
pub const FORCE_BLOCK: usize = 1024;

const _: () = assert!(FORCE_BLOCK % CHUNK == 0);

/// Particles per block of the parallel pair loop over `n` particles on `threads` threads
/// (see [`compute`]): a pair whose two particles lie in the same block of consecutive
/// indices is evaluated and scattered by the task of that block; only a pair across
/// blocks goes through its slot, at the cost of a second pass. One block per thread
/// (a multiple of `CHUNK`, at least [`FORCE_BLOCK`]) leaves the fewest such pairs: on the
/// 10k bed in Morton order 16.5 / 12.3 / 2.9 % of the contact pairs cross blocks of
/// 1024 / 2048 / 5120 (`bench_bed` prints the shares), and on 2 threads blocks of 5120
/// ran at 9.8–10.4e6 particle-steps/s against 8.6–9.6e6 for 1024 and 8.5–9.7e6 for 2560
/// (`benches/compare_liggghts.sh`). The result does not depend on the block: every particle sums
/// its contributions in the same order whatever the blocks (see [`compute`]).
pub fn force_block(n: usize, threads: usize) -> usize {
    n.div_ceil(threads.max(1))
        .div_ceil(CHUNK)
        .saturating_mul(CHUNK)
        .max(FORCE_BLOCK)
}

/// The mutable state of a range of particles and of their pair slots (the half list's,
/// which follow the particles in index order), cut in two for two tasks.
trait Split: Sized + Send {
    /// The state of the first `particles` particles, whose pairs fill the first `slots`
    /// slots, and that of the rest.
    fn split_at(self, particles: usize, slots: usize) -> (Self, Self);
}

/// Runs `leaf` on ranges of `lo..hi` that start at multiples of `grain` and hold at most
/// `grain` particles (`lo` a multiple of it), each with its part of `state`, as a tree of
/// rayon tasks, and folds the results with `combine` (slot offsets `half`).
fn in_tasks<S: Split, R: Send>(
    (lo, hi): (usize, usize),
    grain: usize,
    half: &[u32],
    state: S,
    leaf: &(impl Fn((usize, usize), S) -> R + Sync),
    combine: fn(R, R) -> R,
) -> R {
    if hi - lo <= grain {
        return leaf((lo, hi), state);
    }
    let mid = lo + ((hi - lo) / 2).div_ceil(grain) * grain;
    let (first, second) = state.split_at(mid - lo, (half[mid] - half[lo]) as usize);
    let (a, b) = rayon::join(
        || in_tasks((lo, mid), grain, half, first, leaf, combine),
        || in_tasks((mid, hi), grain, half, second, leaf, combine),
    );
    combine(a, b)
}

/// What the first phase of the parallel loop writes: springs, results and in-range flags
/// of the pair slots, and the particles' outputs.
struct CrossState<'a> {
    xi: SpringSlots<'a>,
    slots: &'a mut [PairOutput],
    active: &'a mut [bool],
    outputs: &'a mut [ParticleOutput],
}

impl Split for CrossState<'_> {
    fn split_at(self, particles: usize, slots: usize) -> (Self, Self) {
        let Self {
            xi,
            slots: results,
            active,
            outputs,
        } = self;
        let (xi, xi_rest) = xi.split_at(slots);
        let (results, results_rest) = results.split_at_mut(slots);
        let (active, active_rest) = active.split_at_mut(slots);
        let (outputs, outputs_rest) = outputs.split_at_mut(particles);
        (
            Self {
                xi,
                slots: results,
                active,
                outputs,
            },
            Self {
                xi: xi_rest,
                slots: results_rest,
                active: active_rest,
                outputs: outputs_rest,
            },
        )
    }
}

/// What the evaluation of a block writes: forces, torques, contact tallies, outputs,
/// wall springs and lubricated pairs of its particles, and the springs of their pair
/// slots.
struct BlockState<'a> {
    f: &'a mut [Vec3],
    t: &'a mut [Vec3],
    tally: &'a mut [Tally],
    outputs: &'a mut [ParticleOutput],
    walls: &'a mut [Vec<History>],
    xi: SpringSlots<'a>,
    lubricated: PairWriters<'a>,
}

impl Split for BlockState<'_> {
    fn split_at(self, particles: usize, slots: usize) -> (Self, Self) {
        let Self {
            f,
            t,
            tally,
            outputs,
            walls,
            xi,
            lubricated,
        } = self;
        let (f, f_rest) = f.split_at_mut(particles);
        let (t, t_rest) = t.split_at_mut(particles);
        let (tally, tally_rest) = tally.split_at_mut(particles);
        let (outputs, outputs_rest) = outputs.split_at_mut(particles);
        let (walls, walls_rest) = walls.split_at_mut(particles);
        let (xi, xi_rest) = xi.split_at(slots);
        let (lubricated, lubricated_rest) = lubricated.split_at(particles);
        (
            Self {
                f,
                t,
                tally,
                outputs,
                walls,
                xi,
                lubricated,
            },
            Self {
                f: f_rest,
                t: t_rest,
                tally: tally_rest,
                outputs: outputs_rest,
                walls: walls_rest,
                xi: xi_rest,
                lubricated: lubricated_rest,
            },
        )
    }
}

/// The pairs across blocks of `block` particles, as the first phase of the parallel loop
/// left them: result and in-range flag per pair slot (valid for those pairs only).
#[derive(Clone, Copy)]
struct Crossing<'a> {
    block: usize,
    slots: &'a [PairOutput],
    active: &'a [bool],
}

/// Where the partners of particle `i` in a later block of `block` particles than its own
/// begin in its upper list `upper` (ascending); None when it has none (most particles:
/// tested first on the last entry alone).
#[inline(always)]
fn later_partners(i: usize, upper: &[u32], block: usize) -> Option<usize> {
    let block_end = (i / block + 1) * block;
    let last = *upper.last()? as usize;
    (last >= block_end).then(|| upper.partition_point(|&j| (j as usize) < block_end))
}

/// First phase of the parallel loop, on the particles `lo..hi` (their slots and outputs in
/// `state`): each pair whose partner lies in a later block of `block` particles into its
/// slot, and its lubricated pair into the owner's [`ParticleOutput::later`] (emptied
/// first; untouched for a particle without such partners).
fn pairs_across_blocks(
    (lo, hi): (usize, usize),
    mut state: CrossState<'_>,
    p: &ParticleSet,
    (ctx, near): (&ForceContext<'_>, &Near),
    pending: Option<&[KeyedSpring]>,
    block: usize,
) {
    let half = ctx.neighbors.half_offsets();
    let base = half[lo] as usize;
    for (i, out) in (lo..hi).zip(state.outputs.iter_mut()) {
        let upper = ctx.neighbors.upper_neighbors(i);
        let Some(inside) = later_partners(i, upper, block) else {
            continue;
        };
        // not dirtying the cache line of an empty list (contact-only runs)
        if !out.later.is_empty() {
            out.later.clear();
        }
        let first = half[i] as usize - base;
        let row = Row::new(i, p, ctx);
        for (k, &j) in upper.iter().enumerate().skip(inside) {
            let s = first + k;
            let pair = pair_forces(
                (&row, j as usize),
                p,
                (ctx, near),
                state.xi.slot(s),
                pending,
                &mut out.later,
            );
            state.active[s] = pair.is_some();
            if let Some(po) = pair {
                state.slots[s] = po;
            }
        }
    }
}

/// Evaluates the block of particles `lo..hi` (its state in `state`): sweeping them in
/// index order, each pair within the block is evaluated and scattered to both partners;
/// a pair across blocks is taken from `crossing` — before the block's own pairs for a
/// partner in an earlier block (whose owner comes first in index order), after them for a
/// partner in a later one. Then each particle's walls and weight. `crossing` None: the
/// serial loop, the block being every particle. Returns the largest
/// [`ParticleOutput::max_overlap_ratio`] of the block.
fn evaluate_block(
    (lo, hi): (usize, usize),
    state: BlockState<'_>,
    p: &ParticleSet,
    (ctx, near): (&ForceContext<'_>, &Near),
    (pending, crossing): (Option<&[KeyedSpring]>, Option<Crossing<'_>>),
    clearance: &WallClearance,
) -> f64 {
    let half = ctx.neighbors.half_offsets();
    let base = half[lo] as usize;
    let BlockState {
        f,
        t,
        tally,
        outputs,
        walls,
        mut xi,
        lubricated,
    } = state;
    let mut lubricated = lubricated.group();
    for (k, i) in (lo..hi).enumerate() {
        let (mut force, mut torque, mut count) = (Vec3::zeros(), Vec3::zeros(), Tally::default());
        if let Some(c) = crossing {
            let (lower, lower_slots) = ctx.neighbors.lower_neighbors(i);
            for (_, &s) in lower
                .iter()
                .zip(lower_slots)
                .take_while(|&(&j, _)| (j as usize) < lo)
            {
                let s = s as usize;
                if c.active[s] {
                    let po = &c.slots[s];
                    force -= po.force;
                    torque += po.torque_second;
                    count.record(po.overlap);
                }
            }
        }
        f[k] = force;
        t[k] = torque;
        tally[k] = count;
    }
    let mut worst = 0.0f64;
    for (k, i) in (lo..hi).enumerate() {
        let upper = ctx.neighbors.upper_neighbors(i);
        let start = lubricated.start();
        // a block's partners in later blocks are in `crossing`, and the first phase left
        // their lubricated pairs in `later` (`hi` is the block's end, or n: no partner)
        let later = crossing.and_then(|c| Some((c, later_partners(i, upper, c.block)?)));
        let inside = later.map_or(upper.len(), |(_, inside)| inside);
        let first = half[i] as usize - base;
        if i + AHEAD < hi {
            // ascending: the far partners last, most rows have none
            let ahead = ctx.neighbors.upper_neighbors(i + AHEAD);
            for &j in ahead
                .iter()
                .rev()
                .take_while(|&&j| j as usize > i + AHEAD + NEAR_INDEX)
            {
                let j = j as usize;
                prefetch(&p.x, j);
                prefetch(&p.v, j);
                prefetch(&p.w, j);
                prefetch(&p.radius, j);
                prefetch(&p.id, j);
                prefetch(f, j - lo);
                prefetch(t, j - lo);
                prefetch(tally, j - lo);
            }
        }
        let row = Row::new(i, p, ctx);
        for (&j, spring) in upper[..inside].iter().zip(xi.slots(first..first + inside)) {
            let j = j as usize;
            if let Some(po) =
                pair_forces((&row, j), p, (ctx, near), spring, pending, lubricated.list)
            {
                f[k] += po.force;
                t[k] += po.torque_first;
                f[j - lo] -= po.force;
                t[j - lo] += po.torque_second;
                tally[k].record(po.overlap);
                tally[j - lo].record(po.overlap);
            }
        }
        if let Some((c, _)) = later {
            let later_slots = half[i] as usize + inside..half[i + 1] as usize;
            for (po, _) in c.slots[later_slots.clone()]
                .iter()
                .zip(&c.active[later_slots])
                .filter(|(_, a)| **a)
            {
                f[k] += po.force;
                t[k] += po.torque_first;
                tally[k].record(po.overlap);
            }
            // ascending partner index: the later blocks' partners after the block's own
            lubricated.list.extend_from_slice(&outputs[k].later);
        }
        lubricated.end_pairs((k, i), start);
        let out = &mut outputs[k];
        out.tally = tally[k];
        let (mut force, mut torque) = (f[k], t[k]);
        wall_and_body_forces(
            i,
            p,
            (ctx, &near.step),
            (&mut *out, &mut *lubricated.list),
            &mut walls[k],
            (&mut force, &mut torque),
            clearance,
        );
        lubricated.close(k, p.mass[i]);
        f[k] = force;
        t[k] = torque;
        // particle i has all its contributions now
        worst = worst.max(out.finish(p.radius[i]));
    }
    worst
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
    if !ctx.walls.is_empty() && (fresh || clearance.origin.len() != n) {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A model of two polystyrene spheres of radii `a`, `b` (mass density 1000 kg/m³)
    /// with the damper of range a/2 and D_lub,min = 1 nm, for the step `dt`.
    fn lubricated_model(a: f64, b: f64, dt: f64) -> (PairModel, (f64, f64)) {
        use crate::colloid::PairGeometry;
        use crate::materials::Mechanical;
        let ps = Mechanical {
            young: 3.6e9,
            poisson: 0.45,
            restitution: 0.6,
            friction: 0.5,
            rolling_friction: 0.01,
            density: 1000.0,
        };
        let mass = |r: f64| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) * ps.density;
        let hertz = HertzPair::new(&ps, a, mass(a), &ps, b, mass(b)).unwrap();
        let geometry = PairGeometry::sphere_sphere(a, b).unwrap();
        let lub = Lubrication::new(1e-3, geometry, 1e-9, 0.5 * a).unwrap();
        let model =
            PairModel::new(hertz, None, None, Some(lub), 1e-26).with_damper(mass(a), mass(b), dt);
        (model, (mass(a), mass(b)))
    }

    /// At or below the minimum gap the model's ready-made damper is the one computed for
    /// the pair, bit for bit, in either order of the masses; bodies of other masses, or
    /// another step, get theirs computed (and differ).
    #[test]
    fn held_damper_at_the_minimum_gap_is_the_computed_one() {
        let (a, dt) = (2.5e-6, 1e-8);
        let (model, (m_a, m_b)) = lubricated_model(a, 1.5 * a, dt);
        let lub = model.lubrication.unwrap();
        let n = Vec3::new(0.0, 0.6, 0.8);
        let step = HalfStep::new(dt);
        let computed = |gap: f64, masses: (f64, f64), step: &HalfStep| {
            let at = lub.coefficient_and_inverse(gap);
            LubricatedPair::new(3, n, at, damper_masses(masses.0, masses.1), step)
        };
        for gap in [-2e-8, -1e-10, 0.0, 0.5e-9, 1e-9] {
            for masses in [(m_a, m_b), (m_b, m_a)] {
                let got = model.lubricated(&lub, (3, n), gap, masses, &step);
                assert_eq!(got, computed(gap, masses, &step), "gap {gap:e}");
                assert_eq!(got, computed(1e-9, masses, &step));
            }
        }
        // above the minimum gap, another mass and another step: computed
        let (m_c, other) = (2.0 * m_a, HalfStep::new(0.5 * dt));
        for (gap, masses, step) in [
            (3e-9, (m_a, m_b), &step),
            (0.0, (m_c, m_b), &step),
            (0.0, (m_a, m_b), &other),
        ] {
            let got = model.lubricated(&lub, (3, n), gap, masses, step);
            assert_eq!(got, computed(gap, masses, step));
            assert_ne!(got.hold, model.held.unwrap().pair.hold);
        }
    }
}
