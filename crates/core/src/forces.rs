//! The pair and wall force loops (SPEC §1–§2): Hertz normal contact with damping,
//! tangential spring with history and Coulomb cap, rolling friction, and on top the
//! tabulated colloid forces. Lubrication is collected here and integrated implicitly in
//! [`crate::integrate`].
//!
//! Forces are gathered per particle over a full neighbour list (rayon-parallel above a
//! size threshold): each pair is evaluated by both partners in the same canonical order
//! (lower id first), so the two results are exact negatives and the run is identical
//! for any thread count.

use rayon::prelude::*;

use crate::Vec3;
use crate::colloid::lubrication::Lubrication;
use crate::colloid::table::ForceTable;
use crate::contact::hertz::{HertzPair, NormalForce};
use crate::contact::multi_hertz::MultiHertz;
use crate::contact::rolling::{default_regularisation, rolling_torque};
use crate::contact::tangential::{contact_velocity, tangential_force};
use crate::domain::Domain;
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
}

impl PairModel {
    /// Largest gap at which the pair interacts, m.
    pub fn range(&self) -> f64 {
        let c = self.colloid.as_ref().map_or(0.0, |t| t.cutoff());
        let l = self.lubrication.as_ref().map_or(0.0, |l| l.range());
        c.max(l)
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

/// A lubricated pair found by the force loop (for the implicit update).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LubricatedPair {
    /// Index of the second particle, or `usize::MAX` for a wall.
    pub other: usize,
    /// Unit normal from the particle to the partner.
    pub normal: Vec3,
    /// Damping coefficient c (N s/m) at the current gap.
    pub coefficient: f64,
}

/// Per-particle outputs of the loop.
#[derive(Clone, Debug, Default)]
pub struct ParticleOutput {
    /// Contact histories after this step.
    pub history: Vec<History>,
    /// Lubricated partners with a larger id (pairs) and walls, for the implicit update.
    pub lubricated: Vec<LubricatedPair>,
    /// Number of contacts (overlap > 0).
    pub contacts: u32,
    /// Largest overlap of this particle's contacts as a fraction of its radius (a state
    /// far beyond elastic contact means the step is too large).
    pub max_overlap_ratio: f64,
    /// Scratch buffer of the wall queries.
    pub wall_scratch: Vec<WallContact>,
}

/// What the loop reads.
pub struct ForceContext<'a> {
    /// Box and periodicity.
    pub domain: &'a Domain,
    /// Neighbours.
    pub neighbors: &'a NeighborList,
    /// Pair models, `pair_models[sa * n_species + sb]`.
    pub pair_models: &'a [PairModel],
    /// Wall models, `wall_models[species * n_walls + wall]`.
    pub wall_models: &'a [PairModel],
    /// Walls.
    pub walls: &'a [Wall],
    /// Number of species.
    pub n_species: usize,
    /// Time step, s.
    pub dt: f64,
    /// Histories of the previous step, per particle, sorted by key.
    pub previous: &'a [Vec<History>],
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
) -> (NormalForce, (f64, f64)) {
    let h = &model.hertz;
    let r = contact_distance - overlap;
    let elastic = mh.force(r);
    let stiffness = mh.stiffness(r);
    let gamma = -2.0 * (5.0f64 / 6.0).sqrt() * h.beta * (stiffness * h.m_eff).sqrt();
    let k_t = stiffness * 4.0 * h.g_eff / h.y_eff;
    let gamma_t = -2.0 * (5.0f64 / 6.0).sqrt() * h.beta * (k_t * h.m_eff).sqrt();
    let damping = gamma * approach;
    let normal = NormalForce {
        total: elastic + damping,
        elastic,
        damping,
        stiffness: if overlap > 0.0 {
            elastic / overlap
        } else {
            0.0
        },
        gamma,
    };
    (normal, (k_t, gamma_t))
}

/// Contact of two bodies seen from body `a` (canonical order).
#[allow(clippy::too_many_arguments)]
fn contact_force(
    model: &PairModel,
    n: &Vec3,
    gap: f64,
    (va, vb): (&Vec3, &Vec3),
    (wa, wb): (&Vec3, &Vec3),
    (ra, rb): (f64, f64),
    (ia, ib): (f64, f64),
    xi: &mut Vec3,
    dt: f64,
) -> (Vec3, Vec3, Vec3) {
    // centre distance at touching shells: a_a + a_b, or a for a wall
    let contact_distance = if rb.is_finite() { ra + rb } else { ra };
    // returns (force on a, tangential force on a, rolling torque on a)
    let overlap = -gap;
    let arm_a = ra - 0.5 * overlap;
    let arm_b = if rb.is_finite() {
        rb - 0.5 * overlap
    } else {
        0.0
    };
    let (approach, v_t) = contact_velocity(va, vb, wa, wb, arm_a, arm_b, n);
    let (normal, (k_t, gamma_t)) = match &model.multi_hertz {
        None => (
            model.hertz.normal(overlap, approach),
            model.hertz.tangential_coefficients(overlap),
        ),
        Some(mh) => multi_hertz_contact(model, mh, contact_distance, overlap, approach),
    };
    let cap = model.hertz.friction * normal.total.max(0.0);
    let f_t = tangential_force(xi, n, &v_t, k_t, gamma_t, cap, dt);
    let (mu_r, r_eff) = (model.hertz.rolling_friction, model.hertz.r_eff);
    let inertia = if ib.is_finite() {
        ia * ib / (ia + ib)
    } else {
        ia
    };
    let w_reg = default_regularisation(mu_r, normal.elastic, r_eff, inertia, dt);
    let m_r = rolling_torque(&(wa - wb), n, mu_r, normal.elastic, r_eff, w_reg);
    (-normal.total * n + f_t, f_t, m_r)
}

fn particle_forces(
    i: usize,
    p: &ParticleSet,
    ctx: &ForceContext<'_>,
    out: &mut ParticleOutput,
) -> (Vec3, Vec3) {
    out.history.clear();
    out.lubricated.clear();
    out.contacts = 0;
    out.max_overlap_ratio = 0.0;
    let (mut force, mut torque) = (Vec3::zeros(), Vec3::zeros());
    let previous = &ctx.previous[i];
    for &j in ctx.neighbors.neighbors(i) {
        let j = j as usize;
        let d = ctx.domain.minimum_image(p.x[j] - p.x[i]);
        let r = d.norm();
        let gap = r - p.radius[i] - p.radius[j];
        let (si, sj) = (p.species[i] as usize, p.species[j] as usize);
        let (lo, hi) = if si <= sj { (si, sj) } else { (sj, si) };
        let model = &ctx.pair_models[lo * ctx.n_species + hi];
        if gap > model.range() || r == 0.0 {
            continue;
        }
        // canonical frame: a = lower id
        let i_is_a = p.id[i] < p.id[j];
        let (a, b) = if i_is_a { (i, j) } else { (j, i) };
        let n_ab = if i_is_a { d / r } else { -d / r };
        let sign = if i_is_a { 1.0 } else { -1.0 };
        let mut f_a = Vec3::zeros();
        if let Some(table) = &model.colloid {
            f_a -= table.force(gap) * n_ab;
        }
        if gap < 0.0 {
            out.contacts += 1;
            out.max_overlap_ratio = out.max_overlap_ratio.max(-gap / p.radius[i]);
            let key = p.id[j];
            let mut xi = find(previous, key);
            let (f_c, f_t, m_r) = contact_force(
                model,
                &n_ab,
                gap,
                (&p.v[a], &p.v[b]),
                (&p.w[a], &p.w[b]),
                (p.radius[a], p.radius[b]),
                (p.inertia[a], p.inertia[b]),
                &mut xi,
                ctx.dt,
            );
            f_a += f_c;
            out.history.push(History { key, xi });
            let arm_i = p.radius[i] + 0.5 * gap;
            // torque on i: arm_i n_ij × F_t,i with n_ij = sign n_ab and F_t,i = sign F_t,a
            torque += arm_i * n_ab.cross(&f_t) + sign * m_r;
        }
        if let Some(lub) = &model.lubrication
            && gap <= lub.range()
            && i_is_a
        {
            out.lubricated.push(LubricatedPair {
                other: j,
                normal: n_ab,
                coefficient: lub.coefficient(gap),
            });
        }
        force += sign * f_a;
    }
    // walls
    let si = p.species[i] as usize;
    for (w, wall) in ctx.walls.iter().enumerate() {
        let model = &ctx.wall_models[si * ctx.walls.len() + w];
        let reach = p.radius[i] + model.range().max(0.0);
        let mut scratch = std::mem::take(&mut out.wall_scratch);
        wall.contacts(&p.x[i], reach, &mut scratch);
        for (k, c) in scratch.iter().enumerate() {
            let gap = c.distance - p.radius[i];
            let n = c.normal;
            if let Some(table) = &model.colloid {
                force -= table.force(gap) * n;
            }
            if gap < 0.0 {
                out.contacts += 1;
                out.max_overlap_ratio = out.max_overlap_ratio.max(-gap / p.radius[i]);
                let key = wall_key(w, k);
                let mut xi = find(previous, key);
                let zero = Vec3::zeros();
                let (f_c, f_t, m_r) = contact_force(
                    model,
                    &n,
                    gap,
                    (&p.v[i], &zero),
                    (&p.w[i], &zero),
                    (p.radius[i], f64::INFINITY),
                    (p.inertia[i], f64::INFINITY),
                    &mut xi,
                    ctx.dt,
                );
                force += f_c;
                out.history.push(History { key, xi });
                torque += (p.radius[i] + 0.5 * gap) * n.cross(&f_t) + m_r;
            }
            if let Some(lub) = &model.lubrication
                && gap <= lub.range()
            {
                out.lubricated.push(LubricatedPair {
                    other: usize::MAX,
                    normal: n,
                    coefficient: lub.coefficient(gap),
                });
            }
        }
        out.wall_scratch = scratch;
    }
    out.history.sort_unstable_by_key(|h| h.key);
    (force, torque)
}

/// Computes contact and colloid forces and torques of every particle into `p.f`, `p.t`
/// (overwritten), and the per-particle outputs.
pub fn compute(p: &mut ParticleSet, ctx: &ForceContext<'_>, outputs: &mut [ParticleOutput]) {
    let n = p.len();
    let mut f = std::mem::take(&mut p.f);
    let mut t = std::mem::take(&mut p.t);
    let state: &ParticleSet = p;
    let body = |(i, ((fi, ti), out)): (usize, ((&mut Vec3, &mut Vec3), &mut ParticleOutput))| {
        let (force, torque) = particle_forces(i, state, ctx, out);
        *fi = force;
        *ti = torque;
    };
    if n >= PARALLEL_THRESHOLD {
        f.par_iter_mut()
            .zip(t.par_iter_mut())
            .zip(outputs.par_iter_mut())
            .enumerate()
            .for_each(body);
    } else {
        f.iter_mut()
            .zip(t.iter_mut())
            .zip(outputs.iter_mut())
            .enumerate()
            .for_each(body);
    }
    p.f = f;
    p.t = t;
}
