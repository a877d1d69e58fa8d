//! Brownian motion of lubricated pairs (issue 27 §1): each pair's response to the other
//! forces made that of its whole resistance, random impulses along its line of centres
//! matched to that resistance, and the drift that keeps the separation distribution
//! Boltzmann's with the gap-dependent damper.
//!
//! **Response.** A pair of masses m_a, m_b (m_b = ∞ for a wall), reduced mass m*, drags
//! γ_a, γ_b along n and damper c has the relative resistance ζ_γ + c along n, ζ_γ =
//! γ_a γ_b/(γ_a + γ_b) (γ_a for a wall): Brownian dynamics' relative mobility with the
//! two-body resistance R = diag(γ_a, γ_b) + c (1, −1)(1, −1)ᵀ is (1, −1) R⁻¹ (1, −1)ᵀ =
//! 1/(ζ_γ + c). Over a half kick h = Δt/2 with the relative normal acceleration a of the
//! other forces, the exact update of the relative normal velocity u is
//! u e^{−X} + a h φ(X), X = (ζ_γ + c) h/m*, φ(x) = (1 − e^{−x})/x. The kicks
//! (`crate::brownian`, x_γ = ζ_γ h/m*) and then the damper's exact update
//! (`crate::integrate::lubricate`, x_c = c h/m*, with the other forces as the pair's
//! forces) give u e^{−x_γ} e^{−x_c} + a h [φ(x_γ) e^{−x_c} + g(x_c)], g(x) = φ(x) − e^{−x}:
//! the decay is e^{−X} (for equal γ/m and for a wall), the response is not (at x_γ ≫ 1
//! and x_c ≫ 1, 1/x_c against 1/X; with the kick's effective force in place of the other
//! forces, φ(x_γ) φ(x_c), 1/x_γ times too weak). The pair's impulse J = m* a h [φ(X) −
//! φ(x_γ) e^{−x_c} − g(x_c)] on a (−J on b) makes it exact, so that the force response
//! is the mobility whose kT multiple the noise's diffusivity is.
//!
//! **Noise.** The kicks' noise (variance s_a + s_b of the relative normal velocity, each
//! particle's (kT/m) c₁,₂ along n) is damped by e^{−x_c} in the sweep. The pair adds the
//! impulses ±J n, J = m* σ ξ (ξ standard normal; the pairwise fluctuation–dissipation
//! balance of dissipative particle dynamics, Español & Warren 1995),
//!
//! ```text
//! σ² = (kT/m*) c₁,₂(X) − e^{−2x_c} (s_a + s_b)   (c₁ before the drift, c₂ after it),
//! ```
//!
//! with c₁, c₂ of `crate::brownian`, so that the composed update of u is that module's
//! Ornstein–Uhlenbeck step at X: at any step ⟨u²⟩ = kT/m* at the end of each step and
//! the long-time relative diffusivity along n is kT/(ζ_γ + c) (exact for equal γ/m and
//! for wall pairs; for unequal γ/m x_γ is the relative motion's mean decay). Without the
//! drags it is the damper's own balance, (kT/m*)(1 − e^{−2x_c}) for unsplit noise; σ → 0
//! as c → 0 (beyond the range there is no pair); a negative round-off is taken as 0. The
//! impulses follow the whole sweep, so a pair's noise is not damped by the other pairs
//! of its particles in the same half kick: exact per isolated pair, approximate for a
//! particle with several dampers.
//!
//! **Drift.** With D_n = kT/(ζ_γ + c(h)) along n and D_t = kT/ζ_γ across it, the relative
//! coordinate's diffusivity D = D_n n nᵀ + D_t (I − n nᵀ) varies with the separation r, and
//! the kicks evaluated at the start of the step bias the density as near a wall
//! (`crate::walls::mobility`, **Drift**) unless the centres are moved by the Itô drift
//! ∇·D Δt of Ermak & McCammon (1978), weighted as there. With ∇·(f n nᵀ + g(I − n nᵀ)) = (f′ + 2(f − g)/r) n in 3D,
//!
//! ```text
//! b = Δt [w(y_n) D_n′ + (2/r)(w(y_n) D_n − w(y_t) D_t)] n,   D_n′ = kT c/(h (ζ_γ + c)²),
//! y_n = (ζ_γ + c) Δt/m*,   y_t = ζ_γ Δt/m*,   w(y) = 1 − y/sinh y,
//! ```
//!
//! (c = 6πηR*²/h, so dc/dh = −c/h; D_n′ = 0 at or below the minimum gap, where c is held;
//! a wall is its tangent plane, no 2/r term) is the drift of the separation; it is shared
//! as the two-body mobility shares it, −(ζ_γ/γ_a) b on a and +(ζ_γ/γ_b) b on b (nothing on
//! a wall), which leaves the centre of friction in place. Applied by the kick before the
//! drift. Invariants: zero without noise, without c and for w = 0 (inertial limit, where
//! the Langevin dynamics is exact in equilibrium); Brownian dynamics' ∇·D for long steps.
//! The damper's jump from c(range) to 0 at the range is not smoothed: the density keeps
//! a step there for long steps (the test's potential keeps its pairs inside the range).
//!
//! **Random numbers.** One normal per pair and half kick, keyed by (run seed, step, lower
//! id, higher id, half kick) — a wall by (particle id, u64::MAX − k) for the particle's
//! k-th wall pair — in a stream of its own (`crate::brownian::pair_normal`); the pairs
//! are visited in the sweep's order of owners, serially, so a trajectory is the same for
//! any thread count and after a restart. All of it runs only when some species moves by
//! Brownian motion and lubrication is implicit; otherwise the steps are those of
//! `crate::integrate`, bit for bit.

use crate::Vec3;
use crate::brownian::{self, Memo};
use crate::lubricated_pairs::LubricatedPairs;
use crate::particles::ParticleSet;
use crate::walls::mobility::WallDrag;

/// What the pair noise needs besides the particles and the pairs.
#[derive(Clone, Copy, Debug)]
pub struct PairBath<'a> {
    /// Run seed.
    pub seed: u64,
    /// The Brownian kicks' factors of the half kick just done (γ, m, kT and noise of each
    /// particle; kT = 0 where Brownian motion is off).
    pub memo: &'a Memo,
    /// Each particle's near-wall drag (empty: the bulk everywhere).
    pub wall_drag: &'a [WallDrag],
    /// Viscosity η, Pa s (the damper's 6πηR*²).
    pub viscosity: f64,
    /// The damper's minimum gap, m.
    pub min_gap: f64,
}

/// One particle's drag along the unit `n`, n·Γ·n, its kick's noise variance of v·n in
/// half kick `half` over h, and its kT; None without drag.
#[inline(always)]
fn along(
    bath: &PairBath<'_>,
    k: usize,
    n: &Vec3,
    (h, half): (f64, usize),
) -> Option<(f64, f64, f64)> {
    let (gamma, mass, kt, variance) = bath.memo.kick(k, half)?;
    // no drag (or NaN): no pair part
    if gamma.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    match bath.wall_drag.get(k).filter(|d| !d.is_bulk()) {
        None => Some((gamma, variance, kt)),
        Some(wall) => {
            let (mut g, mut s) = (0.0, 0.0);
            for (axis, factor) in wall.axes.iter().zip(wall.factors) {
                let p = axis.dot(n).powi(2);
                let (_, sigma) = brownian::Factors::drag(gamma * factor, mass, kt, h);
                g += gamma * factor * p;
                s += sigma[half] * sigma[half] * p;
            }
            Some((g, s, kt))
        }
    }
}

/// The pair's impulse J (on a; −J on b): the response correction and the noise; and, in
/// the kick before the drift, the drift b of the separation along n (module docs).
struct PairKick {
    impulse: f64,
    /// (b ζ_γ/γ_a, b ζ_γ/γ_b): the displacements of a (−) and b (+) along n, m.
    drift: (f64, f64),
}

/// One pair: kT (0: no noise), the kicks' noise variance s_a + s_b along n, damper c with
/// its `hold` H = m*(1 − e^{−x_c}) and `drive` D = m* h g(x_c), the relative normal
/// acceleration of the other forces, and (for the drift) the gap (0: held at the minimum
/// gap) and the separation r (∞ for a wall).
struct PairInputs {
    kt: f64,
    variance: f64,
    coefficient: f64,
    hold: f64,
    drive: f64,
    accel: f64,
    gap: f64,
    separation: f64,
}

/// The factors of a pair's bodies over the half step (bulk pairs of one kind share them),
/// with the inputs (γ_a, γ_b along n, 1/m_a, 1/m_b, Δt, radii a_a, a_b, η) they came from.
#[derive(Clone, Copy, Debug)]
struct DragFactors {
    key: [f64; 8],
    /// ζ_γ, N s/m.
    zeta: f64,
    /// 1/m* and m*.
    inv_sum: f64,
    m_eff: f64,
    /// h and 1/h, s and 1/s.
    h: f64,
    inv_h: f64,
    /// φ(x_γ).
    phi: f64,
    /// w(y_t) D_t / kT = w(ζ_γ Δt/m*)/ζ_γ.
    tangential: f64,
    /// The damper's 6πηR*² (N s) and its inverse.
    strength: f64,
    inv_strength: f64,
    /// ζ_γ/γ_a and ζ_γ/γ_b (0 for a wall): the drift's shares.
    shares: (f64, f64),
}

impl DragFactors {
    const NONE: Self = Self {
        key: [f64::NAN; 8],
        zeta: 0.0,
        inv_sum: 0.0,
        m_eff: 0.0,
        h: 0.0,
        inv_h: 0.0,
        phi: 0.0,
        tangential: 0.0,
        strength: 0.0,
        inv_strength: 0.0,
        shares: (0.0, 0.0),
    };

    fn new(key: [f64; 8]) -> Self {
        let [ga, gb, inv_a, inv_b, dt, ra, rb, viscosity] = key;
        let wall = !gb.is_finite();
        let zeta = if wall { ga } else { ga * gb / (ga + gb) };
        let inv_sum = inv_a + inv_b;
        let h = 0.5 * dt;
        let x = zeta * h * inv_sum;
        let e = (-x).exp_m1();
        let r_eff = if wall { ra } else { ra * rb / (ra + rb) };
        let strength = 6.0 * std::f64::consts::PI * viscosity * r_eff * r_eff;
        Self {
            key,
            zeta,
            inv_sum,
            m_eff: 1.0 / inv_sum,
            h,
            inv_h: 1.0 / h,
            phi: -e / x,
            tangential: brownian::drift_weight(2.0 * x) / zeta,
            strength,
            inv_strength: 1.0 / strength,
            shares: (zeta / ga, if wall { 0.0 } else { zeta / gb }),
        }
    }
}

impl PairInputs {
    fn kick(&self, drag: &DragFactors, half: usize, xi: f64) -> PairKick {
        let (zeta, c, h, inv_sum) = (drag.zeta, self.coefficient, drag.h, drag.inv_sum);
        let zn = zeta + c;
        let (phi, split, wn) = brownian::step_factors(zn * h * inv_sum);
        // e^{−x_c} and g(x_c) of the damper's J = D a − H u (`LubricatedPair`)
        let (decay, g) = (1.0 - self.hold * inv_sum, self.drive * inv_sum * drag.inv_h);
        let response = phi - drag.phi * decay - g;
        let share = if half == 0 { split.0 } else { split.1 };
        let variance = (self.kt * share * inv_sum - decay * decay * self.variance).max(0.0);
        let impulse = drag.m_eff * (self.accel * h * response + variance.sqrt() * xi);
        let drift = if half == 0 && self.kt > 0.0 {
            let inv_zn = 1.0 / zn;
            let dn = self.kt * inv_zn;
            // D_n′ = kT c/(h ζ_n²), c/h = c² /(6πηR*²)
            let slope = if self.gap > 0.0 {
                dn * c * c * drag.inv_strength * inv_zn
            } else {
                0.0
            };
            let geometric = if self.separation.is_finite() {
                2.0 / self.separation * (wn * dn - self.kt * drag.tangential)
            } else {
                0.0
            };
            let b = 2.0 * h * (wn * slope + geometric);
            (b * drag.shares.0, b * drag.shares.1)
        } else {
            (0.0, 0.0)
        };
        PairKick { impulse, drift }
    }
}

/// The pairs' part of half kick `half` (0 before the drift, 1 after the forces) of step
/// `step` over dt/2, after the lubrication sweep of that half kick with the other forces:
/// on every lubricated pair whose particles have drag, the response correction; where
/// they (or the one) move by Brownian motion, the noise ±J n and (`half` 0) the drift of
/// the separation (module docs). Serial, in the order of the pairs' owners.
pub fn half_kick(
    p: &mut ParticleSet,
    lubricated: &LubricatedPairs,
    bath: &PairBath<'_>,
    (dt, step, half): (f64, u64, usize),
) {
    let h = 0.5 * dt;
    let mut drag = DragFactors::NONE;
    for a in 0..lubricated.len() {
        let pairs = lubricated.of(a);
        if pairs.is_empty() {
            continue;
        }
        let inv_a = 1.0 / p.mass[a];
        let mut walls = 0u64;
        for lp in pairs {
            let n = lp.normal;
            let Some((ga, sa, kt_a)) = along(bath, a, &n, (h, half)) else {
                break;
            };
            let wall = lp.other == usize::MAX;
            let (gb, sb, kt_b, key_ids) = if wall {
                walls += 1;
                let key = (p.id[a], u64::MAX - (walls - 1));
                (f64::INFINITY, 0.0, kt_a, key)
            } else {
                let Some((gb, sb, kt_b)) = along(bath, lp.other, &n, (h, half)) else {
                    continue;
                };
                let (i, j) = (p.id[a], p.id[lp.other]);
                (gb, sb, kt_b, (i.min(j), i.max(j)))
            };
            let kt = if kt_a > 0.0 && kt_b > 0.0 { kt_a } else { 0.0 };
            let (ra, rb) = (p.radius[a], if wall { 0.0 } else { p.radius[lp.other] });
            let inv_b = lp.partner_inv_mass;
            let key = [ga, gb, inv_a, inv_b, dt, ra, rb, bath.viscosity];
            if drag.key != key {
                drag = DragFactors::new(key);
            }
            // the damper's gap from c = 6πηR*²/h (R* of the bodies' radii, as the damper's)
            let (gap, separation) = if half == 0 && kt > 0.0 {
                let gap = drag.strength / lp.coefficient;
                // within round-off of the minimum gap: held
                let gap = if gap <= bath.min_gap * (1.0 + 1e-9) {
                    0.0
                } else {
                    gap
                };
                (gap, if wall { f64::INFINITY } else { ra + rb + gap })
            } else {
                (0.0, f64::INFINITY)
            };
            let fb = if wall {
                Vec3::zeros()
            } else {
                p.f[lp.other] * inv_b
            };
            let inputs = PairInputs {
                kt,
                variance: sa + sb,
                coefficient: lp.coefficient,
                hold: lp.hold,
                drive: lp.drive,
                accel: (p.f[a] * inv_a - fb).dot(&n),
                gap,
                separation,
            };
            let xi = if kt > 0.0 {
                brownian::pair_normal(bath.seed, step, key_ids, half as u64)
            } else {
                0.0
            };
            let kick = inputs.kick(&drag, half, xi);
            p.v[a] += n * (kick.impulse * inv_a);
            p.x[a] -= n * kick.drift.0;
            if !wall {
                p.v[lp.other] -= n * (kick.impulse * lp.partner_inv_mass);
                p.x[lp.other] += n * kick.drift.1;
            }
        }
    }
}
