//! Time integration (SPEC §1.5): velocity Verlet for translation and rotation, and the
//! implicit treatment of the squeeze-film damper so the step is set by contact
//! stiffness, not by lubrication.
//!
//! Lubrication is split symmetrically around the drift: after each half kick of
//! velocity Verlet the damper acts for half a step, so the drift moves particles with
//! the damped velocity. For each lubricated pair, swept in a fixed order (Gauss–Seidel,
//! as in Vázquez-Quesada & Ellero's semi-implicit scheme), the relative normal velocity
//! u obeys du/dt = a − (c/m*) u over the half step h, with a the relative normal
//! acceleration from all other forces and c the damper coefficient; its exact solution
//! u(h) = a m*/c + (u₀ − a m*/c) e^{−ch/m*} is imposed by an equal and opposite
//! impulse. It is unconditionally stable, reaches the quasi-steady squeeze-film speed
//! a m*/c when c h/m* ≫ 1, and conserves momentum exactly.
//!
//! The fluid's linear drag −γ v (`ParticleSet::damping`, SPEC §5) is integrated exactly in
//! each half kick as well: with the other forces F constant over the half step h,
//! dv/dt = (F − γv)/m gives v(h) = v₀ + (F − γv₀)/m · h φ(γh/m), φ(x) = (1 − e^{−x})/x.
//! It relaxes to F/γ without overshoot however short m/γ is against the step (in a dense
//! cell the drag relaxation time of a particle is far below the DEM step); without drag
//! (γ = 0) it is the plain kick, bit for bit. The lubrication sweep after such a kick
//! takes the kick's effective force (F − γv₀)φ as the pair's other forces.

use rayon::prelude::*;

use crate::Vec3;
use crate::domain::Domain;
use crate::lubricated_pairs::{LUBRICATION_BLOCK, LubricatedPair, LubricatedPairs};
use crate::particles::ParticleSet;

/// Particle count from which the kick and drift passes run in parallel (when the pool
/// has more than one thread). Measured with the held fluid forces' threshold on study
/// 1's staggered chip at 30 ms (3880 particles, 2 threads, six paired alternating
/// rounds): at 2048 against 8192, 51 against 60 ns per particle-step (median per-round
/// ratio 0.86), one thread unchanged. Results do not depend on it (the passes are per
/// particle).
pub const PARALLEL_THRESHOLD: usize = 2048;

/// Particles per parallel task of the passes.
const CHUNK: usize = 1024;

fn parallel(n: usize) -> bool {
    n >= PARALLEL_THRESHOLD && rayon::current_num_threads() > 1
}

/// The factors of one particle's half kick over h = dt/2 — φ(γh/m), h/m and h/I — with
/// the γ, m and I they were computed from.
#[derive(Clone, Copy, Debug)]
pub(crate) struct KickFactors {
    gamma: f64,
    mass: f64,
    inertia: f64,
    phi: f64,
    h_over_m: f64,
    h_over_i: f64,
}

impl KickFactors {
    /// Matches no particle (NaN equals nothing).
    const NONE: Self = Self {
        gamma: f64::NAN,
        mass: f64::NAN,
        inertia: f64::NAN,
        phi: f64::NAN,
        h_over_m: f64::NAN,
        h_over_i: f64::NAN,
    };

    /// The factors of drag `gamma` > 0, mass and inertia.
    fn new(gamma: f64, (mass, inertia): (f64, f64), dt: f64) -> Self {
        let h = 0.5 * dt;
        let x = gamma * h / mass;
        let phi = -(-x).exp_m1() / x;
        Self {
            gamma,
            mass,
            inertia,
            phi,
            h_over_m: h / mass,
            h_over_i: h / inertia,
        }
    }
}

/// Each particle's [`KickFactors`] of its last kick with drag, reused while its γ, m, I
/// and the step stay the same: between fluid exchanges a particle's drag coefficient
/// rarely changes, so the kicks do without the exponential and the three divisions. The
/// factors are a function of those inputs only, so a reused entry is the value the kick
/// would compute — whichever particle left it there (after a reordering, insertion or
/// deletion an entry is simply recomputed when its inputs differ).
#[derive(Clone, Debug, Default)]
pub struct KickMemo {
    dt: f64,
    entries: Vec<KickFactors>,
}

impl KickMemo {
    /// The entries of `n` particles for steps of `dt` (all recomputed when `dt` changed).
    fn entries(&mut self, n: usize, dt: f64) -> &mut [KickFactors] {
        if self.dt != dt {
            self.dt = dt;
            self.entries.clear();
        }
        self.entries.resize(n, KickFactors::NONE);
        &mut self.entries[..n]
    }
}

/// Half kick of one particle: v += (F − γv) dt/(2m) φ(γ dt/(2m)) (module docs; v += F
/// dt/(2m) when γ = 0), ω += T dt/(2I), with drag its factors from `memo`. Returns the
/// effective force (F − γv₀)φ (F when γ = 0).
#[inline(always)]
fn kick(
    v: &mut Vec3,
    w: &mut Vec3,
    (f, t, gamma): (&Vec3, &Vec3, f64),
    (m, inertia): (f64, f64),
    (dt, memo): (f64, &mut KickFactors),
) -> Vec3 {
    if gamma > 0.0 {
        if memo.gamma != gamma || memo.mass != m || memo.inertia != inertia {
            *memo = KickFactors::new(gamma, (m, inertia), dt);
        }
        let effective = (f - *v * gamma) * memo.phi;
        *v += effective * memo.h_over_m;
        *w += t * memo.h_over_i;
        effective
    } else {
        // without drag the two divisions cost less than the memo's loads
        let h = 0.5 * dt;
        *v += f * (h / m);
        *w += t * (h / inertia);
        *f
    }
}

/// The largest |component| of the velocity `b` when every component of `a`, `b`, `c` is
/// finite, NaN otherwise (0 · ±∞ and 0 · NaN are NaN).
#[inline(always)]
fn probe(a: &Vec3, b: &Vec3, c: &Vec3) -> f64 {
    (a + b + c).sum() * 0.0 + b.amax()
}

/// The larger of two probes, NaN when either is.
#[inline(always)]
fn worst(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// Applies `body(x, v, w, (f, t, γ), (m, I), factors)` to every particle, in parallel
/// above the threshold.
fn for_each_particle<F>(p: &mut ParticleSet, memo: &mut [KickFactors], body: F)
where
    F: Fn(&mut Vec3, &mut Vec3, &mut Vec3, (&Vec3, &Vec3, f64), (f64, f64), &mut KickFactors)
        + Sync,
{
    let n = p.len();
    let (x, v, w) = (&mut p.x, &mut p.v, &mut p.w);
    let (f, t, g, m, inertia) = (&p.f, &p.t, &p.damping, &p.mass, &p.inertia);
    if parallel(n) {
        x.par_iter_mut()
            .zip(v.par_iter_mut())
            .zip(w.par_iter_mut())
            .zip(f.par_iter().zip(t.par_iter()).zip(g.par_iter()))
            .zip(
                m.par_iter()
                    .zip(inertia.par_iter())
                    .zip(memo.par_iter_mut()),
            )
            .with_min_len(CHUNK)
            .for_each(|((((x, v), w), ((f, t), g)), ((m, i), k))| {
                body(x, v, w, (f, t, *g), (*m, *i), k)
            });
    } else {
        for k in 0..n {
            body(
                &mut x[k],
                &mut v[k],
                &mut w[k],
                (&f[k], &t[k], g[k]),
                (m[k], inertia[k]),
                &mut memo[k],
            );
        }
    }
}

/// [`Domain::wrap`] of a position, with the remainder (a libm `fmod`) only for the
/// coordinates outside the box: inside, (x − lo) mod L = x − lo exactly, so the result is
/// the same lo + (x − lo).
#[inline(always)]
pub(crate) fn wrap(domain: &Domain, x: &mut Vec3) {
    for k in 0..3 {
        if domain.periodic[k] {
            let (lo, length) = (domain.lo[k], domain.hi[k] - domain.lo[k]);
            let from_lo = x[k] - lo;
            x[k] = if (0.0..length).contains(&from_lo) {
                lo + from_lo
            } else {
                lo + from_lo.rem_euclid(length)
            };
        }
    }
}

/// Drift x += v dt, then positions wrapped into the box along periodic axes.
pub fn drift(p: &mut ParticleSet, dt: f64, domain: &Domain) {
    let body = |x: &mut Vec3, v: &Vec3| {
        *x += *v * dt;
        wrap(domain, x);
    };
    if parallel(p.len()) {
        p.x.par_iter_mut()
            .zip(p.v.par_iter())
            .with_min_len(CHUNK)
            .for_each(|(x, v)| body(x, v));
    } else {
        p.x.iter_mut().zip(&p.v).for_each(|(x, v)| body(x, v));
    }
}

/// Half kick of velocity Verlet with the current forces, torques and drag over dt/2.
pub fn half_kick(p: &mut ParticleSet, dt: f64, memo: &mut KickMemo) {
    let memo = memo.entries(p.len(), dt);
    for_each_particle(p, memo, |_, v, w, ft, mi, k| {
        kick(v, w, ft, mi, (dt, k));
    });
}

/// What [`half_kick_effective`] writes of one particle: v, ω, its effective force and its
/// kick factors.
type KickOut<'a> = (
    (&'a mut Vec3, &'a mut Vec3),
    (&'a mut Vec3, &'a mut KickFactors),
);

/// What [`half_kick_effective`] reads of one particle: F, T, γ, m and I.
type KickIn<'a> = (((&'a Vec3, &'a Vec3), &'a f64), (&'a f64, &'a f64));

/// [`half_kick`] that also writes each particle's effective force of the kick to
/// `effective` (the forces the following [`lubricate`] must take when there is drag).
pub fn half_kick_effective(
    p: &mut ParticleSet,
    dt: f64,
    memo: &mut KickMemo,
    effective: &mut [Vec3],
) {
    let n = p.len();
    let memo = memo.entries(n, dt);
    let (v, w) = (&mut p.v, &mut p.w);
    let (f, t, g, m, inertia) = (&p.f, &p.t, &p.damping, &p.mass, &p.inertia);
    let body = |((v, w), (e, k)): KickOut<'_>, (((f, t), g), (m, i)): KickIn<'_>| {
        *e = kick(v, w, (f, t, *g), (*m, *i), (dt, k));
    };
    if parallel(n) {
        v.par_iter_mut()
            .zip(w.par_iter_mut())
            .zip(effective[..n].par_iter_mut().zip(memo.par_iter_mut()))
            .zip(f.par_iter().zip(t.par_iter()).zip(g.par_iter()))
            .zip(m.par_iter().zip(inertia.par_iter()))
            .with_min_len(CHUNK)
            .for_each(|((out, ftg), mi)| body(out, (ftg, mi)));
    } else {
        let outs = v
            .iter_mut()
            .zip(w.iter_mut())
            .zip(effective.iter_mut().zip(memo.iter_mut()));
        let ins = f.iter().zip(t).zip(g).zip(m.iter().zip(inertia));
        for (out, input) in outs.zip(ins) {
            body(out, input);
        }
    }
}

/// [`half_kick`] then [`drift`] in one pass (no lubrication between them).
pub fn kick_drift(p: &mut ParticleSet, dt: f64, domain: &Domain, memo: &mut KickMemo) {
    let memo = memo.entries(p.len(), dt);
    for_each_particle(p, memo, |x, v, w, ft, mi, k| {
        let mut vk = *v;
        kick(&mut vk, w, ft, mi, (dt, k));
        *v = vk;
        *x += vk * dt;
        wrap(domain, x);
    });
}

/// The largest velocity component |v_i,a| (m/s) when every position, velocity and
/// angular velocity is finite; None otherwise (one pass, for the blow-up check).
pub fn is_finite(p: &ParticleSet) -> Option<f64> {
    let s: f64 = if parallel(p.len()) {
        (p.x.par_iter(), p.v.par_iter(), p.w.par_iter())
            .into_par_iter()
            .with_min_len(CHUNK)
            .map(|(x, v, w)| probe(x, v, w))
            .reduce(|| 0.0, worst)
    } else {
        (0..p.len())
            .map(|k| probe(&p.x[k], &p.v[k], &p.w[k]))
            .fold(0.0, worst)
    };
    (!s.is_nan()).then_some(s)
}

/// [`half_kick`] and then [`is_finite`] in one pass.
pub fn half_kick_is_finite(p: &mut ParticleSet, dt: f64, memo: &mut KickMemo) -> Option<f64> {
    let n = p.len();
    let memo = memo.entries(n, dt);
    let (x, v, w) = (&p.x, &mut p.v, &mut p.w);
    let (f, t, g, m, inertia) = (&p.f, &p.t, &p.damping, &p.mass, &p.inertia);
    let s: f64 = if parallel(n) {
        v.par_iter_mut()
            .zip(w.par_iter_mut())
            .zip(x.par_iter())
            .zip(f.par_iter().zip(t.par_iter()).zip(g.par_iter()))
            .zip(
                m.par_iter()
                    .zip(inertia.par_iter())
                    .zip(memo.par_iter_mut()),
            )
            .with_min_len(CHUNK)
            .map(|((((v, w), x), ((f, t), g)), ((m, i), k))| {
                let (mut vk, mut wk) = (*v, *w);
                kick(&mut vk, &mut wk, (f, t, *g), (*m, *i), (dt, k));
                (*v, *w) = (vk, wk);
                probe(x, &vk, &wk)
            })
            .reduce(|| 0.0, worst)
    } else {
        let mut s = 0.0;
        for k in 0..n {
            // the kicked values probed from registers (reading them back from the
            // arrays stalled on the store of each)
            let (mut vk, mut wk) = (v[k], w[k]);
            kick(
                &mut vk,
                &mut wk,
                (&f[k], &t[k], g[k]),
                (m[k], inertia[k]),
                (dt, &mut memo[k]),
            );
            (v[k], w[k]) = (vk, wk);
            s = worst(s, probe(&x[k], &vk, &wk));
        }
        s
    };
    (!s.is_nan()).then_some(s)
}

/// The explicit squeeze-film force F = −c (v_a − v_b)·n n on every lubricated pair, equal
/// and opposite, added to the forces of the current evaluation (SPEC §2.6); stable only
/// for dt < m*/c (SPEC §1.5, reported by the time-step bounds).
pub fn explicit_lubrication(p: &mut ParticleSet, lubricated: &LubricatedPairs) {
    for a in 0..lubricated.len() {
        for lp in lubricated.of(a) {
            let n = lp.normal;
            let vb = if lp.other == usize::MAX {
                Vec3::zeros()
            } else {
                p.v[lp.other]
            };
            let f = n * (-lp.coefficient * (p.v[a] - vb).dot(&n));
            p.f[a] += f;
            if lp.other != usize::MAX {
                p.f[lp.other] -= f;
            }
        }
    }
}

/// The implicit (exact-exponential) update of one lubricated pair over half a step h, the
/// velocities having just received the kick of the other forces over h: the impulse J =
/// D a − H u on the first body along the normal (−that on the second) that takes the
/// relative normal velocity from u (`u_now`) to where the damper relaxes it under the
/// relative normal acceleration a (`accel`) over h (see [`LubricatedPair`]).
#[inline(always)]
fn lubrication_impulse(lp: &LubricatedPair, u_now: f64, accel: f64) -> f64 {
    lp.drive * accel - lp.hold * u_now
}

/// [`lubrication_impulse`] of the pair of particles `a` (1/m_a `inv_a`), `b` (indices of
/// `v`, `f`).
#[inline(always)]
fn relax_pair(
    v: &mut [Vec3],
    f: &[Vec3],
    ((a, inv_a), b): ((usize, f64), usize),
    lp: &LubricatedPair,
) {
    let (va, vb) = (v[a], v[b]);
    let (dva, dvb) = pair_impulse(lp, inv_a, (&va, &vb), (&(f[a] * inv_a), &f[b]));
    v[a] = va + dva;
    v[b] = vb - dvb;
}

/// The velocity changes of `a` (+; 1/m_a `inv_a`) and of the partner (−) from
/// [`lubrication_impulse`] of the pair `lp` at velocities `va`, `vb`, with `fa_inv` =
/// f_a/m_a and the partner's force `fb`.
#[inline(always)]
fn pair_impulse(
    lp: &LubricatedPair,
    inv_a: f64,
    (va, vb): (&Vec3, &Vec3),
    (fa_inv, fb): (&Vec3, &Vec3),
) -> (Vec3, Vec3) {
    let n = lp.normal;
    let inv_b = lp.partner_inv_mass;
    let u_now = (va - vb).dot(&n);
    let accel = (fa_inv - fb * inv_b).dot(&n);
    let impulse = lubrication_impulse(lp, u_now, accel);
    (n * (impulse * inv_a), n * (impulse * inv_b))
}

/// The velocity change of a particle (1/m `inv_a`) at velocity `va` with `fa_inv` = f/m
/// from [`lubrication_impulse`] of its wall pair `lp`.
#[inline(always)]
fn wall_impulse(lp: &LubricatedPair, inv_a: f64, va: &Vec3, fa_inv: &Vec3) -> Vec3 {
    let n = lp.normal;
    let u_now = va.dot(&n);
    let accel = fa_inv.dot(&n);
    let impulse = lubrication_impulse(lp, u_now, accel);
    n * (impulse * inv_a)
}

/// The lubricated pairs of the particles `first..first + v.len()` that
/// [`LubricatedPairs::in_block`] gives, on the velocities `v` and forces `f` of those
/// particles. An owner's velocity and f/m stay in registers over its pairs (each partner
/// has a higher index, never the owner itself): the same operations in the same order as
/// [`relax_pair`] pair by pair.
fn sweep_block(first: usize, v: &mut [Vec3], f: &[Vec3], lubricated: &LubricatedPairs) {
    for a in 0..v.len() {
        let (pairs, walls, inv_a) = lubricated.in_block(first + a);
        if pairs.is_empty() && walls.is_empty() {
            continue;
        }
        let fa_inv = f[a] * inv_a;
        let mut va = v[a];
        for lp in pairs {
            let b = lp.other - first;
            let vb = v[b];
            let (dva, dvb) = pair_impulse(lp, inv_a, (&va, &vb), (&fa_inv, &f[b]));
            va += dva;
            v[b] = vb - dvb;
        }
        for lp in walls {
            va += wall_impulse(lp, inv_a, &va, &fa_inv);
        }
        v[a] = va;
    }
}

/// The implicit (exact-exponential) lubrication update of every lubricated pair over half
/// a step, the h its pairs were built for (see `relax_pair`), swept Gauss–Seidel in a
/// fixed order: block by block of [`LUBRICATION_BLOCK`] particles (within a block: owner
/// — the lower index — in index order, then its pairs in the order the force loop listed
/// them, walls last), the blocks in parallel above the threshold since they share no
/// particle, then the pairs across blocks in owner order. The order depends only on the
/// particle indices, so the result is bit-identical for any thread count; every pair's
/// impulse is equal and opposite, so momentum is conserved exactly.
///
/// `kicked`: the effective forces of the preceding half kick ([`half_kick_effective`])
/// when the particles have drag, None for their forces `p.f`.
pub fn lubricate(p: &mut ParticleSet, kicked: Option<&[Vec3]>, lubricated: &LubricatedPairs) {
    let n = p.len();
    debug_assert_eq!(lubricated.len(), n);
    let (v, f) = (&mut p.v, kicked.unwrap_or(&p.f));
    if parallel(n) {
        v.par_chunks_mut(LUBRICATION_BLOCK)
            .zip(f.par_chunks(LUBRICATION_BLOCK))
            .enumerate()
            .for_each(|(k, (v, f))| sweep_block(k * LUBRICATION_BLOCK, v, f, lubricated));
    } else {
        for (k, (v, f)) in v
            .chunks_mut(LUBRICATION_BLOCK)
            .zip(f.chunks(LUBRICATION_BLOCK))
            .enumerate()
        {
            sweep_block(k * LUBRICATION_BLOCK, v, f, lubricated);
        }
    }
    for (a, inv_a, lp) in lubricated.across_blocks() {
        relax_pair(v, f, ((a, inv_a), lp.other), lp);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One particle of mass 2 kg, inertia 1 kg m², force `f` and damping `gamma`.
    fn one(f: Vec3, gamma: f64) -> ParticleSet {
        let mut p = ParticleSet::default();
        p.push(
            0,
            Vec3::zeros(),
            Vec3::zeros(),
            Vec3::zeros(),
            1.0,
            2.0,
            1.0,
        );
        p.f[0] = f;
        p.damping[0] = gamma;
        p
    }

    /// dv/dt = (F − γv)/m from rest over h = dt/2 gives v = (F/γ)(1 − e^{−γh/m}): for
    /// γh/m = 0.1 and 50 (a drag relaxation time 1/100 of the half step, where an
    /// explicit kick overshoots 50-fold), to round-off (1e-14); without damping the
    /// kick is F h/m bit for bit. The effective force of the kick is m Δv/h.
    #[test]
    fn damped_kick_relaxes_exactly_and_without_overshoot() {
        let (m, dt) = (2.0, 0.2);
        let h = 0.5 * dt;
        let target = Vec3::new(1.5, -0.5, 0.25);
        for x in [0.1, 50.0] {
            let gamma = x * m / h;
            let mut p = one(gamma * target, gamma);
            let mut eff = vec![Vec3::zeros()];
            let mut memo = KickMemo::default();
            half_kick_effective(&mut p, dt, &mut memo, &mut eff);
            let want = target * (1.0 - (-x).exp());
            assert!(
                (p.v[0] - want).norm() < 1e-14 * want.norm(),
                "x = {x}: {:?}",
                p.v[0]
            );
            assert!((eff[0] * (h / m) - p.v[0]).norm() < 1e-14 * want.norm());
            // a second half kick keeps approaching the target, never past it
            half_kick(&mut p, dt, &mut memo);
            let want = target * (1.0 - (-2.0 * x).exp());
            assert!((p.v[0] - want).norm() < 1e-14 * want.norm());
        }
        let f = Vec3::new(0.3, 0.7, -1.1);
        let mut p = one(f, 0.0);
        half_kick(&mut p, dt, &mut KickMemo::default());
        assert_eq!(p.v[0], f * (h / m));
    }

    /// A kick with the memoised factors equals one with fresh factors bit for bit: the
    /// same particles kicked again, after their drag changed, with another step, in
    /// another order (the entries they find are of a particle of another mass, of
    /// another inertia, of both) and without drag.
    #[test]
    fn memoised_kick_factors_give_the_fresh_kick() {
        let three = |rotate: bool, gamma: f64| {
            let mut p = ParticleSet::default();
            let bodies = [(2.0, 1.0, 0.3), (3.5, 1.0, -1.2), (3.5, 0.4, 0.8)];
            for k in 0..3 {
                let (m, i, s) = bodies[(k + usize::from(rotate)) % 3];
                p.push(
                    0,
                    Vec3::zeros(),
                    Vec3::new(s, 0.1, 0.0),
                    Vec3::zeros(),
                    1.0,
                    m,
                    i,
                );
                p.f[k] = Vec3::new(1.0, -s, 0.5);
                p.t[k] = Vec3::new(0.0, s, 2.0);
                p.damping[k] = gamma;
            }
            p
        };
        let kicked = |p: &mut ParticleSet, dt: f64, memo: &mut KickMemo| {
            let mut eff = vec![Vec3::zeros(); p.len()];
            half_kick_effective(p, dt, memo, &mut eff);
            (p.v.clone(), p.w.clone(), eff)
        };
        let mut memo = KickMemo::default();
        for (rotate, gamma, dt) in [
            (false, 3.0, 0.2),
            (false, 3.0, 0.2),
            (false, 7.0, 0.2),
            (false, 7.0, 0.1),
            (true, 7.0, 0.1),
            (true, 0.0, 0.1),
        ] {
            let (mut a, mut b) = (three(rotate, gamma), three(rotate, gamma));
            let fresh = kicked(&mut b, dt, &mut KickMemo::default());
            assert_eq!(
                kicked(&mut a, dt, &mut memo),
                fresh,
                "{rotate} {gamma} {dt}"
            );
        }
    }

    #[test]
    fn fast_wrap_equals_domain_wrap_bit_for_bit() {
        let domain = Domain::new(
            Vec3::new(-1.3e-5, 0.7e-5, 0.0),
            Vec3::new(2.9e-5, 4.1e-5, 1.0e-5),
            [true, true, false],
        )
        .unwrap();
        let (lo, hi) = (domain.lo, domain.hi);
        let l = hi - lo;
        let mut values = vec![f64::NAN, f64::INFINITY, -f64::INFINITY, 0.0, -0.0];
        for k in 0..3 {
            for v in [
                lo[k],
                hi[k],
                lo[k] + l[k] * 0.5,
                lo[k] - 1e-9,
                hi[k] + 1e-9,
                hi[k] - 1e-21,
            ] {
                // the neighbouring doubles of the edges included (below 0.0: −5e-324)
                let (up, down) = (v.next_up(), v.next_down());
                values.extend([v, up, down, v - l[k], v + 3.0 * l[k]]);
            }
        }
        for &a in &values {
            for &b in &values[..8] {
                let mut fast = Vec3::new(a, b, a);
                let mut reference = fast;
                wrap(&domain, &mut fast);
                domain.wrap(&mut reference);
                for k in 0..3 {
                    assert_eq!(
                        fast[k].to_bits(),
                        reference[k].to_bits(),
                        "{a} {b} axis {k}"
                    );
                }
            }
        }
    }
}
