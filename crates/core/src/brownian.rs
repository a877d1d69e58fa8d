//! Brownian motion of particles in the bulk (issue 27 §1): the random kicks that match
//! the drag the integrator applies exactly, translational and rotational.
//!
//! **The update.** With the drag −γv applied exactly (`crate::integrate`), a half kick
//! over h solves dv/dt = (F − γv)/m + noise. Its exact Ornstein–Uhlenbeck (OU) solution
//! is v(h) = v₀ e^{−x} + (F/γ)(1 − e^{−x}) + √(kT/m (1 − e^{−2x})) ξ, x = γh/m, ξ standard
//! normal per component: the deterministic part is the existing kick, bit for bit, and
//! the noise is added after it. Velocity Verlet then drifts with the velocity u after
//! the first half kick, x += u Δt. With the same noise in both half kicks the kinetic
//! energy is exact at any step, but the displacement per step is u Δt with u thermal,
//! so the diffusion coefficient comes out kT/γ · x coth x (50 kT/γ at Δt = 100 m/γ).
//! The noise of the step is therefore split unevenly between the two half kicks, with
//! variances (kT/m) c₁ before the drift and (kT/m) c₂ after it,
//!
//! ```text
//! c₁ = tanh(x)/x − e^{−2x},   c₂ = 1 − e^{−2x} tanh(x)/x,
//! ```
//!
//! the unique split for which, without forces and at any x:
//! - the velocity at the end of each step has ⟨v_i²⟩ = kT/m (equipartition:
//!   e^{−2x}⟨u²⟩ + (kT/m) c₂ = kT/m, ⟨u²⟩ = e^{−2x} kT/m + (kT/m) c₁ = (kT/m) tanh(x)/x);
//! - the drift velocities u_n are AR(1) with coefficient e^{−2x}, so the long-time
//!   diffusion coefficient Δt ⟨u²⟩ coth(x)/2 equals kT/γ exactly.
//!
//! As x → 0 both variances are (kT/m) 2x (1 + O(x)), the fluctuation–dissipation
//! balance 2γkT h/m²; γ = 0 gives no noise. Constant forces move only the mean, so the
//! drift velocity F/γ is unchanged. Rotation is the same with ω, the rotational drag
//! γ_r = 8πη a_h³ (a_h the hydrodynamic radius) and the inertia I.
//!
//! **Composition.** The Brownian path replaces each half kick of velocity Verlet by
//! [`half_kick`] (exact drag, rotational drag, noise); the implicit lubrication sweep
//! follows each, taking the other forces F as the pairs' forces, and then each lubricated
//! pair's response correction, noise and drift ([`crate::pair_noise`]); without noise
//! (only a near-wall drag) the sweep takes the kick's effective force (F − γv₀)φ. Near a
//! wall the translational drag is the anisotropic tensor of [`crate::walls::mobility`]
//! and the update runs along its principal axes, each with its own coefficient
//! ([`half_kick`]); the kick before the drift also moves the centre by the near-wall
//! drift w(y) ∇·D Δt that keeps the equilibrium density unbiased at any step
//! ([`crate::walls::mobility`], **Drift**).
//! With Brownian motion on, the fluid leaves its linear drag and the rotational Stokes
//! drag out of the forces and torques ([`crate::flow::CouplingView::exact_drag`]).
//!
//! **Random numbers.** Counter-based: the normals of a particle's half kick are a
//! function of (run seed, step, particle id, half kick, component) only — SplitMix64
//! (Steele, Lea & Flood 2014) outputs of a state hashed from the key, in pairs by
//! Marsaglia's polar method — so a trajectory is the same for any thread count, particle
//! order or restart, and the checkpoint needs no generator state beyond the seed and the
//! step count. With Brownian motion off the steps are those of `crate::integrate`, bit
//! for bit.

use std::f64::consts::PI;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::Vec3;
use crate::particles::ParticleSet;
use crate::properties::Water;
use crate::species::Species;
use crate::walls::mobility::WallDrag;

/// Whether particles move by Brownian motion (`SimulationConfig::brownian`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Brownian {
    /// Off for every species.
    Off,
    /// On for every species (needs a prescribed flow or a coupled fluid for the drag).
    On,
    /// On for the species whose Péclet number is at most [`AUTO_PECLET`]
    /// ([`Brownian::applies`]), when there is a fluid.
    #[default]
    Auto,
}

/// Convective velocity scale of the `auto` rule, m/s: a permeate flux of 36 L m⁻² h⁻¹,
/// the slow transport to a membrane where diffusion competes.
pub const AUTO_VELOCITY: f64 = 1e-5;

/// Largest Péclet number Pe = a_h U/D = 6πη a_h² U/kT at which `auto` turns Brownian
/// motion on. At Pe = 10 a particle diffuses √(2/Pe) ≈ 0.45 radii while the flow carries
/// it one radius, which changes where it deposits; the threshold is a_h ≈ 0.46 µm at
/// 20 °C and ≈ 0.85 µm at 80 °C (the studies' 4–5 µm spheres: Pe ≈ 190–290 at 20 °C,
/// ≥ 55 at 80 °C).
pub const AUTO_PECLET: f64 = 10.0;

impl Brownian {
    /// Whether the species moves by Brownian motion in `water`.
    pub fn applies(self, species: &Species, water: &Water) -> bool {
        match self {
            Brownian::Off => false,
            Brownian::On => true,
            Brownian::Auto => peclet(species, water) <= AUTO_PECLET,
        }
    }

    /// The default (`auto`): left out of a serialised configuration, so configurations
    /// written before the setting existed read back unchanged.
    pub fn is_default(&self) -> bool {
        *self == Brownian::default()
    }
}

/// The species' Péclet number 6πη a_h² U/kT at [`AUTO_VELOCITY`].
pub fn peclet(species: &Species, water: &Water) -> f64 {
    let a = species.radius() * species.hydrodynamic_factor;
    6.0 * PI * water.viscosity * a * a * AUTO_VELOCITY / water.thermal_energy()
}

/// The drag coefficients the Brownian kicks match: γ from the fluid (`damping`), and the
/// rotational Stokes drag γ_r = 8πη a_h³ (N m s); the near-wall correction of the
/// translational drag is [`crate::walls::mobility`].
#[derive(Clone, Copy, Debug)]
pub struct Mobility {
    /// 8πη, Pa s.
    eta8pi: f64,
}

impl Mobility {
    /// The bulk mobility in a medium of viscosity `viscosity` (Pa s).
    pub fn bulk(viscosity: f64) -> Self {
        Self {
            eta8pi: 8.0 * PI * viscosity,
        }
    }

    /// γ_r of a sphere of hydrodynamic radius `a` (m), N m s.
    #[inline(always)]
    pub fn rotational(&self, a: f64) -> f64 {
        self.eta8pi * a * a * a
    }
}

/// What the Brownian kicks need besides the particles: the run seed, kT per species (0:
/// no noise) and the mobility.
#[derive(Clone, Debug)]
pub struct Thermostat {
    /// Run seed.
    pub seed: u64,
    /// kT of each species, J (0 where Brownian motion is off).
    pub kt: Vec<f64>,
    /// Drag coefficients.
    pub mobility: Mobility,
}

/// SplitMix64's output function (Stafford's Mix13): a bijection of u64.
#[inline(always)]
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// SplitMix64's increment.
const GOLDEN: u64 = 0x9e37_79b9_7f4a_7c15;

/// Separates this stream from other uses of the run seed.
const STREAM: u64 = 0x4272_6f77_6e69_616e;

/// The state of the normals of particle `id`'s half kick `half` (0, 1) of step `step`.
#[inline(always)]
fn key(seed: u64, step: u64, id: u64, half: u64) -> u64 {
    let mut h = mix(seed ^ STREAM);
    h = mix(h ^ step.wrapping_mul(GOLDEN));
    h = mix(h ^ id);
    mix(h ^ (half + 1).wrapping_mul(GOLDEN))
}

/// Separates the pair noise's stream (`crate::pair_noise`) from the particles'.
const PAIR_STREAM: u64 = 0x5061_6972_4e6f_6973;

/// The state of the normal of the lubricated pair (`lo`, `hi`) in half kick `half` of
/// step `step`: `lo` < `hi` the two particle ids, or a particle id and u64::MAX − k for
/// its k-th wall.
#[inline(always)]
fn pair_key(seed: u64, step: u64, (lo, hi): (u64, u64), half: u64) -> u64 {
    let mut h = mix(seed ^ PAIR_STREAM);
    h = mix(h ^ step.wrapping_mul(GOLDEN));
    h = mix(h ^ lo);
    h = mix(h ^ hi);
    mix(h ^ (half + 1).wrapping_mul(GOLDEN))
}

/// The `k`-th SplitMix64 output of state `state` as a uniform on (−1, 1].
#[inline(always)]
fn symmetric(state: u64, k: u64) -> f64 {
    let z = mix(state.wrapping_add(k.wrapping_mul(GOLDEN)));
    ((z >> 11) + 1) as f64 * (2.0 / (1u64 << 53) as f64) - 1.0
}

/// The standard normal of the lubricated pair (`lo`, `hi`) ([`pair_key`]) in half kick
/// `half` of step `step` under `seed`: the first of a pair by Marsaglia's polar method.
#[inline(always)]
pub fn pair_normal(seed: u64, step: u64, pair: (u64, u64), half: u64) -> f64 {
    let state = pair_key(seed, step, pair, half);
    let mut k = 0;
    loop {
        let (u, v) = (symmetric(state, k + 1), symmetric(state, k + 2));
        k += 2;
        let s = u * u + v * v;
        if s < 1.0 && s > 0.0 {
            return u * (-2.0 * s.ln() / s).sqrt();
        }
    }
}

/// Six standard normals from the SplitMix64 outputs of state `state`: three pairs by
/// Marsaglia's polar method (pairs of uniforms on (−1, 1] until one falls inside the
/// unit disc, on average 1.27 tries; no trigonometric function).
#[inline(always)]
pub fn normals(state: u64) -> [f64; 6] {
    let symmetric = |k: u64| symmetric(state, k);
    let mut out = [0.0; 6];
    let mut k = 0;
    for p in 0..3 {
        loop {
            let (u, v) = (symmetric(k + 1), symmetric(k + 2));
            k += 2;
            let s = u * u + v * v;
            if s < 1.0 && s > 0.0 {
                let f = (-2.0 * s.ln() / s).sqrt();
                out[2 * p] = u * f;
                out[2 * p + 1] = v * f;
                break;
            }
        }
    }
    out
}

/// The six normals of particle `id`'s half kick `half` of step `step` under `seed`.
pub fn kick_normals(seed: u64, step: u64, id: u64, half: u64) -> [f64; 6] {
    normals(key(seed, step, id, half))
}

/// (c₁, c₂) of the module docs at x = γh/m ≥ 0, without cancellation for small x.
pub fn noise_split(x: f64) -> (f64, f64) {
    split_from(x, -(-2.0 * x).exp_m1(), || x.tanh() / x)
}

/// [`noise_split`] from a = 1 − e^{−2x} and tanh(x)/x (asked for only at x ≥ 1e-2).
#[inline(always)]
fn split_from(x: f64, a: f64, tanh_over_x: impl FnOnce() -> f64) -> (f64, f64) {
    let b = if x < 1e-2 {
        // 1 − tanh(x)/x
        let x2 = x * x;
        x2 * (1.0 / 3.0 - x2 * (2.0 / 15.0 - x2 * (17.0 / 315.0)))
    } else {
        1.0 - tanh_over_x()
    };
    (a - b, a + (1.0 - a) * b)
}

/// φ(x) = (1 − e^{−x})/x, [`noise_split`] (c₁, c₂) and [`drift_weight`] w(2x) at x > 0,
/// from one exponential: with e = e^{−x} − 1, 1 − e^{−2x} = −e(2 + e), tanh x = a/(2 − a)
/// and sinh 2x = a(2 − a)/(2(1 − a)), a = 1 − e^{−2x} (the forms each of those functions
/// evaluates, to a few ulp).
#[inline(always)]
pub(crate) fn step_factors(x: f64) -> (f64, (f64, f64), f64) {
    let e = (-x).exp_m1();
    let a = -e * (2.0 + e);
    let split = split_from(x, a, || a / ((2.0 - a) * x));
    // 2x/sinh 2x; e^{−2x} below ε/2 leaves a = 1: 0, w = 1
    let weight = weight_from(2.0 * x, || 4.0 * x * (1.0 - a) / (a * (2.0 - a)));
    (-e / x, split, weight)
}

/// The weight w(y) = 1 − y/sinh y of the near-wall drift ∇·D Δt along an axis with
/// y = γ_d Δt/m ([`crate::walls::mobility`], **Drift**): → y²/6 for y → 0 (the inertial
/// dynamics makes the drift itself), → 1 for y → ∞ (Brownian dynamics), in [0, 1);
/// the Taylor series below y = 1e-2 (truncation < 1e-15 relative), the closed form above
/// (round-off ~ 6e-16/y² relative, from the cancellation in 1 − y/sinh y).
/// A negative or NaN y gives 0 (no drift).
pub fn drift_weight(y: f64) -> f64 {
    weight_from(y, || y / y.sinh())
}

/// [`drift_weight`] from y/sinh y (asked for only at y ≥ 1e-2).
#[inline(always)]
fn weight_from(y: f64, y_over_sinh: impl FnOnce() -> f64) -> f64 {
    if y.is_nan() || y <= 0.0 {
        0.0
    } else if y < 1e-2 {
        let y2 = y * y;
        y2 * (1.0 / 6.0 - y2 * (7.0 / 360.0 - y2 * (31.0 / 15120.0)))
    } else {
        // sinh overflows to ∞ beyond y ≈ 710, where y/sinh y is 0 to double precision
        1.0 - y_over_sinh()
    }
}

/// The factors of one particle's Brownian half kick, with the inputs they came from.
#[derive(Clone, Copy, Debug)]
pub struct Factors {
    key: [f64; 5],
    phi: f64,
    h_over_m: f64,
    phi_r: f64,
    h_over_i: f64,
    sigma_v: [f64; 2],
    sigma_w: [f64; 2],
}

impl Factors {
    const NONE: Self = Self {
        key: [f64::NAN; 5],
        phi: 0.0,
        h_over_m: 0.0,
        phi_r: 0.0,
        h_over_i: 0.0,
        sigma_v: [0.0; 2],
        sigma_w: [0.0; 2],
    };

    /// φ(x) = (1 − e^{−x})/x (1 at x = 0) and the two noise amplitudes √(kT/m c₁,₂).
    pub(crate) fn drag(gamma: f64, mass: f64, kt: f64, h: f64) -> (f64, [f64; 2]) {
        if gamma > 0.0 {
            let x = gamma * h / mass;
            let (c1, c2) = noise_split(x);
            let s = kt / mass;
            (-(-x).exp_m1() / x, [(s * c1).sqrt(), (s * c2).sqrt()])
        } else {
            (1.0, [0.0; 2])
        }
    }

    fn new(key: [f64; 5], dt: f64) -> Self {
        let [gamma, mass, inertia, gamma_r, kt] = key;
        let h = 0.5 * dt;
        let (phi, sigma_v) = Self::drag(gamma, mass, kt, h);
        let (phi_r, sigma_w) = Self::drag(gamma_r, inertia, kt, h);
        Self {
            key,
            phi,
            h_over_m: h / mass,
            phi_r,
            h_over_i: h / inertia,
            sigma_v,
            sigma_w,
        }
    }
}

/// Each particle's [`Factors`], reused while its γ, m, I, γ_r, kT and the step repeat
/// (a function of those inputs only, as `integrate::KickMemo`).
#[derive(Clone, Debug, Default)]
pub struct Memo {
    dt: f64,
    entries: Vec<Factors>,
}

impl Memo {
    /// Particle `k`'s drag γ, mass m, kT and translational noise variance (kT/m) c of half
    /// kick `half` ([`noise_split`]; the bulk one, also for a particle near a wall) as of
    /// its last [`half_kick`]; None before any.
    #[inline(always)]
    pub(crate) fn kick(&self, k: usize, half: usize) -> Option<(f64, f64, f64, f64)> {
        let f = self.entries.get(k)?;
        let [gamma, mass, _, _, kt] = f.key;
        let s = f.sigma_v[half];
        Some((gamma, mass, kt, s * s))
    }
}

/// Particles per parallel task.
const CHUNK: usize = 1024;

/// Brownian half kick `half` (0 before the drift, 1 after the force evaluation) of step
/// `step` over dt/2: v += (F − γv) h/m φ(γh/m) + σ_v ξ, ω += (T − γ_r ω) h/I φ(γ_r h/I) +
/// σ_ω ζ (module docs), with a_h the particles' hydrodynamic radii. Writes each
/// particle's effective force (F − γv₀)φ to `effective` (for the lubrication sweep).
/// Per particle, so the result does not depend on the thread count.
///
/// Near a wall (`wall_drag[k]` not the bulk; `wall_drag` empty: bulk everywhere) the
/// drag tensor is γ Σ_d k_d e_d e_dᵀ ([`crate::walls::mobility`]) and the same update
/// runs along each principal axis e_d with γ k_d: its own φ and noise amplitudes, the
/// normals projected on the axes (ξ·e_d, again independent standard normals), so that
/// fluctuation–dissipation holds per direction. The kick before the drift (`half` 0)
/// also moves the centre by the near-wall drift Σ_d w(γ k_d Δt/m) e_d (e_d·∇·D) Δt
/// ([`drift_weight`], [`crate::walls::mobility`] **Drift**), with ∇·D = (kT/γ)
/// `WallDrag::divergence` at the start of the step; nothing without noise (kT = 0).
pub fn half_kick(
    p: &mut ParticleSet,
    hydrodynamic_radius: &[f64],
    wall_drag: &[WallDrag],
    thermostat: &Thermostat,
    (dt, step, half): (f64, u64, usize),
    memo: &mut Memo,
    effective: &mut [Vec3],
) {
    let n = p.len();
    if memo.dt != dt {
        memo.dt = dt;
        memo.entries.clear();
    }
    memo.entries.resize(n, Factors::NONE);
    let (x, v, w) = (&mut p.x, &mut p.v, &mut p.w);
    let (f, t, g, m, inertia) = (&p.f, &p.t, &p.damping, &p.mass, &p.inertia);
    let (id, species) = (&p.id, &p.species);
    let body = |k: usize,
                (x, v, w): (&mut Vec3, &mut Vec3, &mut Vec3),
                e: &mut Vec3,
                fac: &mut Factors| {
        let kt = thermostat.kt[species[k] as usize];
        let gamma_r = thermostat.mobility.rotational(hydrodynamic_radius[k]);
        let inputs = [g[k], m[k], inertia[k], gamma_r, kt];
        if fac.key != inputs {
            *fac = Factors::new(inputs, dt);
        }
        if let Some(wall) = wall_drag.get(k).filter(|d| !d.is_bulk()) {
            let z = if kt > 0.0 {
                kick_normals(thermostat.seed, step, id[k], half as u64)
            } else {
                [0.0; 6]
            };
            let xi = Vec3::new(z[0], z[1], z[2]);
            let (mut dv, mut eff) = (Vec3::zeros(), Vec3::zeros());
            for (axis, factor) in wall.axes.iter().zip(wall.factors) {
                let gamma = g[k] * factor;
                let (phi, sigma) = Factors::drag(gamma, m[k], kt, 0.5 * dt);
                let fd = (f[k].dot(axis) - gamma * v.dot(axis)) * phi;
                eff += axis * fd;
                dv += axis * (fd * fac.h_over_m + sigma[half] * xi.dot(axis));
            }
            *v += dv;
            if half == 0 && kt > 0.0 && g[k] > 0.0 {
                *x += wall_drift(wall, (g[k], m[k], kt), dt);
            }
            *w += (t[k] - *w * gamma_r) * fac.phi_r * fac.h_over_i;
            *w += Vec3::new(z[3], z[4], z[5]) * fac.sigma_w[half];
            *e = eff;
            return;
        }
        let eff = (f[k] - *v * g[k]) * fac.phi;
        *v += eff * fac.h_over_m;
        *w += (t[k] - *w * gamma_r) * fac.phi_r * fac.h_over_i;
        if kt > 0.0 {
            let z = kick_normals(thermostat.seed, step, id[k], half as u64);
            *v += Vec3::new(z[0], z[1], z[2]) * fac.sigma_v[half];
            *w += Vec3::new(z[3], z[4], z[5]) * fac.sigma_w[half];
        }
        *e = eff;
    };
    let entries = &mut memo.entries[..n];
    if n >= crate::integrate::PARALLEL_THRESHOLD && rayon::current_num_threads() > 1 {
        x.par_iter_mut()
            .zip(v.par_iter_mut())
            .zip(w.par_iter_mut())
            .zip(effective[..n].par_iter_mut().zip(entries.par_iter_mut()))
            .enumerate()
            .with_min_len(CHUNK)
            .for_each(|(k, (((x, v), w), (e, fac)))| body(k, (x, v, w), e, fac));
    } else {
        for (k, (((x, v), w), (e, fac))) in x
            .iter_mut()
            .zip(v.iter_mut())
            .zip(w.iter_mut())
            .zip(effective.iter_mut().zip(entries.iter_mut()))
            .enumerate()
        {
            body(k, (x, v, w), e, fac);
        }
    }
}

/// The near-wall drift of one step Δt = `dt` of a particle of bulk drag γ > 0, mass m and
/// kT ([`half_kick`]): (kT/γ) Δt Σ_d w(γ k_d Δt/m) e_d (e_d · `WallDrag::divergence`).
fn wall_drift(wall: &WallDrag, (gamma, mass, kt): (f64, f64, f64), dt: f64) -> Vec3 {
    let mut b = Vec3::zeros();
    for (axis, factor) in wall.axes.iter().zip(wall.factors) {
        let weight = drift_weight(gamma * factor * dt / mass);
        b += axis * (weight * axis.dot(&wall.divergence));
    }
    b * (kt / gamma * dt)
}

/// The largest move of the step in radii, |u| Δt/a, over the particles at their drift
/// velocities u, with that particle's index (0, 0 without particles): the runaway check
/// of a Brownian step, whose end-of-step velocities are thermal (‖v‖ Δt overstates the
/// move by up to √(x/tanh x)).
pub fn largest_move(p: &ParticleSet, dt: f64) -> (f64, usize) {
    let mut out = (0.0, 0);
    for k in 0..p.len() {
        let r = (p.v[k].norm_squared() * dt * dt / (p.radius[k] * p.radius[k])).sqrt();
        // a NaN move is the largest
        if r > out.0 || r.is_nan() {
            out = (r, k);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// c₁ and c₂ against their closed forms at x from 1e-8 to 1e3 (relative 1e-12 where
    /// the direct form is accurate, x ≥ 0.1), their small-x limit 2x (relative 1e-7 at
    /// x = 1e-8), both positive, and the two identities of the module docs to round-off.
    #[test]
    fn noise_split_is_accurate_and_balanced() {
        for x in [1e-8, 1e-5, 1e-3, 9.9e-3, 1e-2, 0.1, 1.0, 5.0, 50.0, 1e3] {
            let (c1, c2) = noise_split(x);
            assert!(c1 > 0.0 && c2 > 0.0, "x = {x}");
            let (e, t) = ((-2.0 * x).exp(), x.tanh() / x);
            if x >= 0.1 {
                assert!((c1 - (t - e)).abs() <= 1e-12 * c1, "x = {x}");
                assert!((c2 - (1.0 - e * t)).abs() <= 1e-12 * c2, "x = {x}");
            }
            // equipartition at the end of the step, ⟨u²⟩ = tanh(x)/x before the drift
            let u2 = e + c1;
            assert!((e * u2 + c2 - 1.0).abs() < 1e-14, "x = {x}");
            assert!((u2 - t).abs() < 1e-14, "x = {x}");
        }
        let (c1, c2) = noise_split(1e-8);
        assert!((c1 / 2e-8 - 1.0).abs() < 1e-7 && (c2 / 2e-8 - 1.0).abs() < 1e-7);
        assert_eq!(noise_split(0.0), (0.0, 0.0));
    }

    /// w(y) = 1 − y/sinh y: against its closed form where that is accurate (y ≥ 1e-2,
    /// 1e-12 relative), continuous across the switch to the series (1e-11 relative, the
    /// closed form's round-off there), → y²/6
    /// at small y and → 1 at large y (within 1e-15 at y = 40), 1 where sinh
    /// overflows, 0 for y ≤ 0 or NaN, and increasing.
    #[test]
    fn drift_weight_limits_and_accuracy() {
        for y in [1e-2, 0.1, 1.0, 10.0, 100.0] {
            let w = drift_weight(y);
            assert!((w / (1.0 - y / y.sinh()) - 1.0).abs() < 1e-12, "y = {y}");
        }
        let (below, above) = (drift_weight(1e-2 * (1.0 - 1e-15)), drift_weight(1e-2));
        assert!((below / above - 1.0).abs() < 1e-11, "{below} vs {above}");
        assert!((drift_weight(1e-6) / (1e-12 / 6.0) - 1.0).abs() < 1e-12);
        assert!((1.0 - drift_weight(40.0)).abs() < 1e-15);
        assert_eq!(drift_weight(1e3), 1.0);
        assert_eq!(drift_weight(0.0), 0.0);
        assert_eq!(drift_weight(-1.0), 0.0);
        assert_eq!(drift_weight(f64::NAN), 0.0);
        let mut last = 0.0;
        for k in 1..=400 {
            let w = drift_weight(10f64.powf(-4.0 + 0.02 * k as f64));
            assert!(w > last && w < 1.0 || w == 1.0, "step {k}");
            last = w;
        }
    }

    /// [`step_factors`] agrees with φ, [`noise_split`] and [`drift_weight`] evaluated
    /// separately at x from 1e-8 to 400: within 1e-13 relative (a few ulp of each form),
    /// w within that plus the closed form's round-off 4e-15/y² (y = 2x; the series below
    /// y = 1e-2 are the same).
    #[test]
    fn step_factors_are_the_separate_ones() {
        for x in [
            1e-8, 1e-4, 4e-3, 6e-3, 9.9e-3, 1e-2, 0.1, 0.7, 3.0, 20.0, 60.0, 400.0,
        ] {
            let (phi, (c1, c2), w) = step_factors(x);
            let (s1, s2) = noise_split(x);
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-13 * b.abs();
            assert!(close(phi, -(-x).exp_m1() / x), "φ at x = {x}");
            assert!(close(c1, s1) && close(c2, s2), "c at x = {x}: {c1} {s1}");
            let (y, want) = (2.0 * x, drift_weight(2.0 * x));
            assert!(
                (w - want).abs() <= (1e-13 + 4e-15 / (y * y)) * want,
                "w at x = {x}"
            );
        }
    }

    /// The normals have mean 0, variance 1 and kurtosis 3 (1.2e6 draws: tolerances
    /// 5 standard errors, 0.005, 0.007, 0.03), and change with each part of the key.
    #[test]
    fn normals_are_standard_and_keyed() {
        let (mut s1, mut s2, mut s4, mut n) = (0.0, 0.0, 0.0, 0.0);
        for id in 0..200_000u64 {
            for z in kick_normals(7, id / 1000, id, id % 2) {
                s1 += z;
                s2 += z * z;
                s4 += z.powi(4);
                n += 1.0;
            }
        }
        let (mean, var) = (s1 / n, s2 / n);
        assert!(mean.abs() < 5.0 / n.sqrt(), "mean {mean}");
        assert!(
            (var - 1.0).abs() < 5.0 * 2f64.sqrt() / n.sqrt(),
            "variance {var}"
        );
        assert!((s4 / n / (var * var) - 3.0).abs() < 0.03, "kurtosis");
        let base = kick_normals(1, 2, 3, 0);
        for other in [
            kick_normals(2, 2, 3, 0),
            kick_normals(1, 3, 3, 0),
            kick_normals(1, 2, 4, 0),
            kick_normals(1, 2, 3, 1),
        ] {
            assert!(base.iter().zip(&other).all(|(a, b)| a != b));
        }
    }
}
