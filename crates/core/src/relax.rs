//! Overlap relaxation of an imported packing before its first step: FIRE (the fast
//! inertial relaxation engine, Bitzek et al., Phys. Rev. Lett. 97, 170201, 2006) on the
//! elastic Hertz energy of the overlapping pairs and particle–wall contacts,
//! U = Σ 8/15 Y* √R* δ^{5/2} (SPEC §1.1; its gradient is the normal force k_n δ).
//!
//! A packing from another code (a LIGGGHTS or LAMMPS data file, a table) has overlaps of
//! a few per cent that are fine in a soft, reduced-stiffness run but blow up at the
//! engine's moduli: a 3 % overlap of a 3.6 GPa sphere stores the energy of an impact at
//! metres per second. FIRE takes the positions down the energy with damped inertial
//! dynamics (mass-weighted, semi-implicit Euler), mixing the velocity towards the force
//! while the power F·v stays positive and stopping it when it turns negative, until the
//! largest overlap is below the target. Colloid forces, friction and the fluid play no
//! part: only where the spheres sit changes; velocities and spins are kept.
//!
//! Parameters (the paper's): N_min = 5, f_inc = 1.1, f_dec = 0.5, α₀ = 0.1, f_α = 0.99,
//! Δt_max = 10 Δt₀, with Δt₀ = 0.2 × 2√(m*/k) at the stiffest initial contact (the
//! velocity-Verlet bound, [`crate::timestep::stiffness_bound`]).

use serde::Serialize;

use crate::Vec3;
use crate::domain::Domain;
use crate::error::{Check, Error, Result};
use crate::forces::PairModel;
use crate::integrate::wrap;
use crate::neighbor::NeighborList;
use crate::particles::ParticleSet;
use crate::walls::{Wall, WallContact};

const N_MIN: u32 = 5;
const F_INC: f64 = 1.1;
const F_DEC: f64 = 0.5;
const ALPHA_START: f64 = 0.1;
const F_ALPHA: f64 = 0.99;
const DT_MAX_FACTOR: f64 = 10.0;

/// What a relaxation did.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RelaxReport {
    /// FIRE iterations taken.
    pub iterations: u64,
    /// Largest overlap over the smaller radius before and after.
    pub initial_max_overlap: f64,
    pub final_max_overlap: f64,
    /// Elastic energy of the overlaps before and after, J.
    pub initial_energy: f64,
    pub final_energy: f64,
    /// Largest displacement of a particle, m.
    pub max_displacement: f64,
}

/// The bodies a relaxation moves and what they press against.
pub(crate) struct Packing<'a> {
    pub domain: &'a Domain,
    pub pair_models: &'a [PairModel],
    pub wall_models: &'a [PairModel],
    pub walls: &'a [Wall],
    pub n_species: usize,
}

/// Elastic forces on every particle (into `f`), the energy and the largest overlap ratio
/// and the stiffest contact's (k, m*), at the positions of `p`.
#[derive(Clone, Copy)]
struct Evaluation {
    energy: f64,
    max_ratio: f64,
    stiffest: (f64, f64),
}

fn evaluate(
    p: &ParticleSet,
    at: &Packing<'_>,
    list: &NeighborList,
    f: &mut [Vec3],
    scratch: &mut Vec<WallContact>,
) -> Evaluation {
    f.iter_mut().for_each(|f| *f = Vec3::zeros());
    let mut out = Evaluation {
        energy: 0.0,
        max_ratio: 0.0,
        stiffest: (0.0, 1.0),
    };
    let mut note = |delta: f64, smaller: f64, hertz: &crate::contact::hertz::HertzPair| {
        let n = hertz.normal(delta, 0.0);
        out.energy += hertz.elastic_energy(delta);
        out.max_ratio = out.max_ratio.max(delta / smaller);
        // the tangent stiffness 2Y*√(R*δ) = 1.5 k_n bounds the explicit step
        let k = 1.5 * n.stiffness;
        if k / hertz.m_eff > out.stiffest.0 / out.stiffest.1 {
            out.stiffest = (k, hertz.m_eff);
        }
        n.elastic
    };
    for i in 0..p.len() {
        for &j in list.neighbors(i) {
            let j = j as usize;
            if j <= i {
                continue;
            }
            let d = at.domain.minimum_image(p.x[j] - p.x[i]);
            let r = d.norm();
            let delta = p.radius[i] + p.radius[j] - r;
            if delta <= 0.0 || r == 0.0 {
                continue;
            }
            let (si, sj) = (p.species[i] as usize, p.species[j] as usize);
            let (lo, hi) = if si <= sj { (si, sj) } else { (sj, si) };
            let model = &at.pair_models[lo * at.n_species + hi];
            let force = note(delta, p.radius[i].min(p.radius[j]), &model.hertz);
            let n = d / r;
            f[i] -= force * n;
            f[j] += force * n;
        }
        for (w, wall) in at.walls.iter().enumerate() {
            wall.contacts(&p.x[i], p.radius[i], scratch);
            let model = &at.wall_models[p.species[i] as usize * at.walls.len() + w];
            for c in scratch.iter() {
                let delta = p.radius[i] - c.distance;
                if delta > 0.0 {
                    let force = note(delta, p.radius[i], &model.hertz);
                    f[i] -= force * c.normal;
                }
            }
        }
    }
    out
}

/// Relaxes the positions of `p` by FIRE until the largest overlap is at most `target` ×
/// the smaller radius, in at most `max_iterations` iterations (an error naming both when
/// it is not reached). `skin` is the neighbour lists' skin (m).
pub(crate) fn relax(
    p: &mut ParticleSet,
    at: &Packing<'_>,
    (target, max_iterations): (f64, u64),
    skin: f64,
) -> Result<RelaxReport> {
    let target = Check::new("target", "1 (overlap / radius)", target).positive()?;
    if max_iterations == 0 {
        return Err(Error::OutOfRange {
            parameter: "max_iterations".into(),
            unit: "1",
            value: 0.0,
            valid: "≥ 1".into(),
        });
    }
    let n = p.len();
    let mut list = NeighborList::new(skin)?;
    list.build(at.domain, &p.x, &p.radius, 0.0)?;
    let (mut f, mut v) = (vec![Vec3::zeros(); n], vec![Vec3::zeros(); n]);
    let mut scratch = Vec::new();
    let start = p.x.clone();
    let first = evaluate(p, at, &list, &mut f, &mut scratch);
    let mut now = first;
    let dt0 =
        0.2 * crate::timestep::stiffness_bound(first.stiffest.1, first.stiffest.0.max(1e-300));
    let (mut dt, mut alpha, mut positive) = (dt0, ALPHA_START, 0u32);
    let mut iterations = 0;
    while now.max_ratio > target {
        if iterations == max_iterations {
            return Err(Error::Invalid {
                parameter: "max_iterations".into(),
                reason: format!(
                    "the overlaps relaxed from {:.3} % to {:.3} % of a radius in {max_iterations} \
                     iterations, not to the target {:.3} %: raise max_iterations, or place the \
                     particles farther apart",
                    100.0 * first.max_ratio,
                    100.0 * now.max_ratio,
                    100.0 * target
                ),
            });
        }
        iterations += 1;
        let power: f64 = f.iter().zip(&v).map(|(f, v)| f.dot(v)).sum();
        if power > 0.0 {
            // v ← (1 − α) v + α |v| F̂, mass-weighted norms
            let vv: f64 = v
                .iter()
                .zip(&p.mass)
                .map(|(v, m)| m * v.norm_squared())
                .sum();
            let ff: f64 = f
                .iter()
                .zip(&p.mass)
                .map(|(f, m)| f.norm_squared() / m)
                .sum();
            let scale = if ff > 0.0 { (vv / ff).sqrt() } else { 0.0 };
            for ((v, f), m) in v.iter_mut().zip(&f).zip(&p.mass) {
                *v = (1.0 - alpha) * *v + alpha * scale * (f / *m);
            }
            positive += 1;
            if positive > N_MIN {
                dt = (dt * F_INC).min(DT_MAX_FACTOR * dt0);
                alpha *= F_ALPHA;
            }
        } else {
            v.iter_mut().for_each(|v| *v = Vec3::zeros());
            dt *= F_DEC;
            alpha = ALPHA_START;
            positive = 0;
        }
        for i in 0..n {
            v[i] += f[i] * (dt / p.mass[i]);
            p.x[i] += v[i] * dt;
            wrap(at.domain, &mut p.x[i]);
        }
        if list.needs_rebuild(at.domain, &p.x) {
            list.build(at.domain, &p.x, &p.radius, 0.0)?;
        }
        now = evaluate(p, at, &list, &mut f, &mut scratch);
        if !now.energy.is_finite() {
            return Err(Error::Invalid {
                parameter: "positions".into(),
                reason: format!("the relaxation diverged at iteration {iterations}"),
            });
        }
    }
    if let Some(i) = (0..n).find(|&i| !at.domain.contains(&p.x[i])) {
        return Err(Error::Invalid {
            parameter: "positions".into(),
            reason: format!(
                "relaxing the overlaps pushed particle id {} out of the domain (a face without \
                 a wall to hold it)",
                p.id[i]
            ),
        });
    }
    let max_displacement =
        p.x.iter()
            .zip(&start)
            .map(|(x, x0)| at.domain.minimum_image(x - x0).norm())
            .fold(0.0, f64::max);
    Ok(RelaxReport {
        iterations,
        initial_max_overlap: first.max_ratio,
        final_max_overlap: now.max_ratio,
        initial_energy: first.energy,
        final_energy: now.energy,
        max_displacement,
    })
}
