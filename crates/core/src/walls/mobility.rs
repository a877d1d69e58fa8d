//! Near-wall hydrodynamics of a sphere (issue 27 §2): the translational drag of a sphere
//! of radius a whose surface is a gap h from a plane wall, relative to Stokes' 6πηa,
//! normal (γ⊥ = γ/λ⊥) and parallel (γ∥ = γ/λ∥) to the wall; the diffusivities are
//! D⊥ = λ⊥ kT/γ and D∥ = λ∥ kT/γ (fluctuation–dissipation per direction).
//!
//! **Normal.** Brenner (1961), exact for a sphere translating normal to a plane in Stokes
//! flow, with α = arccosh(1 + h/a):
//!
//! ```text
//! 1/λ⊥ = (4/3) sinh α Σ_{n≥1} n(n+1)/((2n−1)(2n+3))
//!        · [ (2 sinh((2n+1)α) + (2n+1) sinh 2α) / (4 sinh²((n+½)α) − (2n+1)² sinh²α) − 1 ],
//! ```
//!
//! or its rational approximation by Bevan & Prieve (2000),
//! λ⊥ = (6h² + 2ah)/(6h² + 9ah + 2a²), within 1.5 % of the series at every gap. Both tend
//! to h/a at contact (the squeeze film 6πηa²/h) and to 1 − 9a/(8z) far away (z = a + h,
//! Lorentz).
//!
//! **Parallel.** Goldman, Cox & Brenner (1967) near contact, 1/λ∥ = −(8/15) ln(h/a) +
//! 0.9588, joined to Faxén's far-field series λ∥ = 1 − (9/16)s + s³/8 − (45/256)s⁴ − s⁵/16,
//! s = a/z (Happel & Brenner 1965), at the gap where the two are equal, h/a =
//! [`PARALLEL_JOIN`], so that λ∥ is continuous (the two differ by up to 8 % between
//! h/a = 0.03 and 0.1, the accuracy of the joined form there).
//!
//! **Model choices.** Gaps below [`MIN_GAP`]·a are evaluated at that floor (the drag stays
//! finite: 1/λ⊥ ≈ 1000 there); the correction of each wall, 1/λ − 1, applies fully up to
//! h = [`RANGE`]·a/2 and is tapered to zero by a smoothstep at h = [`RANGE`]·a, so that the
//! drag is continuous in the gap. Several walls within range add their corrections to the
//! resistance tensor (the linear superposition approximation). Rotation and the
//! translation–rotation coupling near the wall are not corrected; the force a fluid
//! exerts on a particle held fixed is left unchanged (only the particle's own motion sees
//! the wall), so a free sphere carried by a flow near a wall moves at λ·u.
//!
//! **Drift.** The kicks (`crate::brownian`) take the friction at the position where each
//! is applied, so the drift velocity u_n of step n (x_{n+1} = x_n + u_n Δt + b(x_n)) obeys
//! u_n = e^{−y} u_{n−1} + s η with y = γΔt/m and ⟨u²⟩ = U = (kT/m) tanh(y/2)/(y/2), all
//! at x_n. To first order in the gradients the stationary density P(x, u) of the centre
//! and the drift velocity, with p = ∫P du, M₁ = ∫u P du and M₂ = ∫u² P du, satisfies
//!
//! ```text
//! −Δt M₁ − b p + (Δt²/2) M₂′ = 0   (no net flux),
//! (1 − e^{−y}) M₁ = −e^{−y} Δt M₂′  (the velocity's balance),   M₂ = U p,
//! ```
//!
//! so without drift (b = 0) p ∝ 1/U: for Δt ≫ m/γ, U = 2kT/(γΔt) and p ∝ 1/D, the bias of
//! the Itô (Euler–Maruyama) step of Brownian dynamics, remedied there by the drift ∇·D of
//! dx = (D F/kT + ∇·D) dt + √(2D) dW (Ermak & McCammon 1978); for Δt ≪ m/γ, U → kT/m and
//! p is uniform (inertial Langevin dynamics with fluctuation–dissipation noise is exact in
//! equilibrium whatever the friction's variation). The uniform density is stationary for
//! b = (Δt²/2) coth(y/2) U′, i.e.
//!
//! ```text
//! b = w(y) ∇·D Δt,   w(y) = 1 − y/sinh y   (→ y²/6 as y → 0, → 1 as y → ∞),
//! ```
//!
//! applied by the kick before the drift along each principal axis with its own y = γ k_d
//! Δt/m (`brownian::drift_weight`). Here ∇·D = (kT/γ) ∇·M, M = R⁻¹, R = I + Σ_w [k⊥ n nᵀ +
//! k∥ (I − n nᵀ)] with k(g) = taper(g)(1/λ(g) − 1) per wall; each wall is taken as its
//! tangent plane (∇h = −n, n the contact normal towards the wall; the curvature of curved
//! walls is left out, relative O(a/R_c)), so
//!
//! ```text
//! ∇·M = (1/a) Σ_w M P_w M n_w,   P_w = k⊥′ n nᵀ + k∥′ (I − n nᵀ),   ′ = d/d(h/a),
//! ```
//!
//! one wall: −(λ⊥′/a) n (away from it). Invariants: zero in the bulk, with `off` and without
//! noise; the uniform density stationary at any y (exactly so per axis when the axes do
//! not turn with position — one plane, parallel planes — and in both limits otherwise),
//! valid while a step's displacement (√(2D⊥Δt), or √(kT m)/γ⊥ for short steps) is small
//! against the gap. The slopes are analytic: Bevan–Prieve's quotient rule, Brenner's
//! series differentiated term by term, both forms of λ∥ (whose slope jumps at the join).

use serde::{Deserialize, Serialize};

use crate::Vec3;
use crate::error::{Error, Result};

/// Which near-wall correction of the drag and the Brownian noise (`wall_mobility` on the
/// simulation configuration).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum WallMobility {
    /// No correction: the bulk drag everywhere (every trajectory as without the setting).
    #[default]
    Off,
    /// Brenner's series normal to the wall, Goldman–Cox–Brenner joined to Faxén parallel.
    Brenner,
    /// Bevan & Prieve's approximation of Brenner's series normal, the same parallel law.
    BevanPrieve,
}

impl WallMobility {
    /// The names of the settings, in the order of the variants.
    pub const NAMES: [&'static str; 3] = ["off", "brenner", "bevan_prieve"];

    /// The setting's name.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// The default (`off`): left out of a serialised configuration, so configurations
    /// written before the setting existed read back unchanged.
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// λ⊥ at the gap ratio h/a (after the floor), or 1 when off.
    pub fn normal(self, h_over_a: f64) -> f64 {
        let g = h_over_a.max(MIN_GAP);
        match self {
            Self::Off => 1.0,
            Self::Brenner => brenner_normal(g),
            Self::BevanPrieve => bevan_prieve_normal(g),
        }
    }

    /// λ∥ at the gap ratio h/a (after the floor), or 1 when off.
    pub fn parallel(self, h_over_a: f64) -> f64 {
        match self {
            Self::Off => 1.0,
            Self::Brenner | Self::BevanPrieve => parallel(h_over_a.max(MIN_GAP)),
        }
    }

    /// λ⊥ and dλ⊥/d(h/a) at the gap ratio h/a: the slope is 0 below the floor (where λ⊥
    /// is held constant) and when off.
    pub fn normal_with_slope(self, h_over_a: f64) -> (f64, f64) {
        let g = h_over_a.max(MIN_GAP);
        let (l, slope) = match self {
            Self::Off => (1.0, 0.0),
            Self::Brenner => brenner_normal_with_slope(g),
            Self::BevanPrieve => (bevan_prieve_normal(g), bevan_prieve_normal_slope(g)),
        };
        (l, if h_over_a < MIN_GAP { 0.0 } else { slope })
    }

    /// dλ∥/d(h/a) at the gap ratio h/a: 0 below the floor and when off.
    pub fn parallel_slope(self, h_over_a: f64) -> f64 {
        match self {
            _ if h_over_a < MIN_GAP => 0.0,
            Self::Off => 0.0,
            Self::Brenner | Self::BevanPrieve => parallel_slope(h_over_a),
        }
    }
}

impl TryFrom<String> for WallMobility {
    type Error = Error;

    fn try_from(s: String) -> Result<Self> {
        match Self::NAMES.iter().position(|n| *n == s) {
            Some(0) => Ok(Self::Off),
            Some(1) => Ok(Self::Brenner),
            Some(2) => Ok(Self::BevanPrieve),
            _ => Err(Error::Invalid {
                parameter: "wall_mobility".into(),
                reason: format!(
                    "{s:?} is not a near-wall correction: give one of {}",
                    Self::NAMES.map(|n| format!("{n:?}")).join(", ")
                ),
            }),
        }
    }
}

impl From<WallMobility> for String {
    fn from(w: WallMobility) -> Self {
        w.name().to_string()
    }
}

/// Smallest gap ratio h/a at which the corrections are evaluated (model choice: below it
/// the gap is taken as this floor, where λ⊥ ≈ 1e-3 and λ∥ ≈ 0.217).
pub const MIN_GAP: f64 = 1e-3;

/// Gap ratio h/a beyond which a wall has no effect (model choice: the correction is full
/// below RANGE/2, where 1/λ⊥ − 1 ≈ 0.11 and 1/λ∥ − 1 ≈ 0.05, and tapered to 0 at RANGE).
pub const RANGE: f64 = 20.0;

/// Gap ratio h/a where the Goldman–Cox–Brenner and Faxén forms of λ∥ are equal (found by
/// bisection; `walls::mobility::tests` checks it).
pub const PARALLEL_JOIN: f64 = 0.034_382_188_652_433_2;

/// λ⊥ of Brenner's series at the gap ratio h/a > 0 (summed until a term is below 1e-16 of
/// the sum; ~ 1/(2α) terms, 350 at h/a = 1e-3).
pub fn brenner_normal(h_over_a: f64) -> f64 {
    brenner_normal_with_slope(h_over_a).0
}

/// λ⊥ of Brenner's series and its slope dλ⊥/d(h/a) at the gap ratio h/a > 0, from one pass
/// over the series and its term-by-term derivative in α: with 1/λ = (4/3) sinh α · S(α)
/// and dα/d(h/a) = 1/sinh α, dλ/d(h/a) = −λ² (4/3) (coth α · S + dS/dα). Each sum is
/// carried until its term is below 1e-16 of it.
pub fn brenner_normal_with_slope(h_over_a: f64) -> (f64, f64) {
    // far beyond any range (z/a > 1e6) the series' terms overflow before they vanish
    if h_over_a > 1e6 {
        let z = 1.0 + h_over_a;
        return (1.0 - 9.0 / (8.0 * z), 9.0 / (8.0 * z * z));
    }
    // arccosh(1 + g) = ln(1 + g + √(g(2 + g))), without the cancellation of cosh⁻¹ near 1
    let alpha = (h_over_a + (h_over_a * (2.0 + h_over_a)).sqrt()).ln_1p();
    let (s1, s2, c2) = (alpha.sinh(), (2.0 * alpha).sinh(), (2.0 * alpha).cosh());
    let (mut sum, mut slope) = (0.0, 0.0);
    for n in 1..100_000 {
        let (term, dterm) = brenner_term(n, alpha, (s1, s2, c2));
        sum += term;
        slope += dterm;
        if term.abs() <= 1e-16 * sum.abs() && dterm.abs() <= 1e-16 * slope.abs() {
            break;
        }
    }
    let lambda = 1.0 / (4.0 / 3.0 * s1 * sum);
    let d_inv = 4.0 / 3.0 * (sum * alpha.cosh() / s1 + slope);
    (lambda, -lambda * lambda * d_inv)
}

/// Term n of Brenner's sum S(α) and its derivative in α (k = 2n + 1; `s` = sinh α,
/// sinh 2α, cosh 2α): c_n (N/Q − 1) and c_n (N′/Q − (N/Q)(Q′/Q)), with N = 2 sinh kα +
/// k sinh 2α, Q = 4 sinh²(kα/2) − k² sinh²α, N′ = 2k (cosh kα + cosh 2α), Q′ = 2k sinh kα
/// − k² sinh 2α (the ratios formed before the products, so that nothing overflows while
/// the terms matter).
fn brenner_term(n: usize, alpha: f64, (s1, s2, c2): (f64, f64, f64)) -> (f64, f64) {
    let k = 2.0 * n as f64 + 1.0;
    let nf = n as f64;
    let c = nf * (nf + 1.0) / ((2.0 * nf - 1.0) * (2.0 * nf + 3.0));
    let (sk, ck) = ((k * alpha).sinh(), (k * alpha).cosh());
    let num = 2.0 * sk + k * s2;
    let sh = (0.5 * k * alpha).sinh();
    let den = 4.0 * sh * sh - k * k * s1 * s1;
    let ratio = num / den;
    let d_num = 2.0 * k * (ck + c2) / den;
    let d_den = (2.0 * k * sk - k * k * s2) / den;
    (c * (ratio - 1.0), c * (d_num - ratio * d_den))
}

/// λ⊥ of Bevan & Prieve (2000) at the gap ratio g = h/a ≥ 0: (6g² + 2g)/(6g² + 9g + 2).
pub fn bevan_prieve_normal(g: f64) -> f64 {
    (6.0 * g * g + 2.0 * g) / (6.0 * g * g + 9.0 * g + 2.0)
}

/// dλ⊥/dg of Bevan & Prieve at g = h/a ≥ 0: (42g² + 24g + 4)/(6g² + 9g + 2)² (the
/// quotient rule, numerator simplified; 1 at contact, where λ⊥ ≈ g).
pub fn bevan_prieve_normal_slope(g: f64) -> f64 {
    let q = 6.0 * g * g + 9.0 * g + 2.0;
    (42.0 * g * g + 24.0 * g + 4.0) / (q * q)
}

/// λ∥ at the gap ratio g = h/a > 0: Goldman–Cox–Brenner below [`PARALLEL_JOIN`], Faxén
/// above (module docs).
pub fn parallel(g: f64) -> f64 {
    if g < PARALLEL_JOIN {
        1.0 / (-(8.0 / 15.0) * g.ln() + 0.9588)
    } else {
        let s = 1.0 / (1.0 + g);
        let s3 = s * s * s;
        1.0 - 9.0 / 16.0 * s + s3 / 8.0 - 45.0 / 256.0 * s3 * s - s3 * s * s / 16.0
    }
}

/// dλ∥/dg at g = h/a > 0, of the form [`parallel`] uses there: (8/15) λ∥²/g below
/// [`PARALLEL_JOIN`], −s² dλ∥/ds above (s = 1/(1 + g); the slope jumps at the join, where
/// only the values were matched).
pub fn parallel_slope(g: f64) -> f64 {
    if g < PARALLEL_JOIN {
        let l = parallel(g);
        8.0 / 15.0 * l * l / g
    } else {
        let s = 1.0 / (1.0 + g);
        let s2 = s * s;
        let d = -9.0 / 16.0 + 3.0 / 8.0 * s2 - 45.0 / 64.0 * s2 * s - 5.0 / 16.0 * s2 * s2;
        -s2 * d
    }
}

/// The taper of a wall's correction at the gap ratio g: 1 up to RANGE/2, a cubic
/// smoothstep to 0 at RANGE (continuous with its derivative).
pub fn taper(g: f64) -> f64 {
    let t = ((g - 0.5 * RANGE) / (0.5 * RANGE)).clamp(0.0, 1.0);
    1.0 - t * t * (3.0 - 2.0 * t)
}

/// d[`taper`]/dg: −6t(1 − t)/(RANGE/2) inside the ramp, 0 outside it (continuous).
pub fn taper_slope(g: f64) -> f64 {
    let t = ((g - 0.5 * RANGE) / (0.5 * RANGE)).clamp(0.0, 1.0);
    -6.0 * t * (1.0 - t) / (0.5 * RANGE)
}

/// A particle's translational drag relative to the bulk γ, as its principal axes `axes`
/// (orthonormal) and factors `factors` (≥ 1): the drag tensor is γ R, R = Σ_d k_d e_d
/// e_dᵀ, and the diffusivity tensor D = (kT/γ) M, M = R⁻¹. The bulk is the identity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallDrag {
    /// Principal axes (unit vectors).
    pub axes: [Vec3; 3],
    /// Drag factors 1/λ along each axis.
    pub factors: [f64; 3],
    /// ∇·M, 1/m: the divergence of the relative mobility (module docs, **Drift**), so that
    /// ∇·D = (kT/γ) `divergence`; zero in the bulk.
    pub divergence: Vec3,
}

/// One wall's resistance increments (1/λ − 1, tapered) normal and parallel, and their
/// slopes in the gap ratio g = h/a.
#[derive(Clone, Copy, Debug)]
struct Increment {
    normal: f64,
    parallel: f64,
    normal_slope: f64,
    parallel_slope: f64,
}

impl Increment {
    /// At the gap ratio g under `law`: w(g)(1/λ − 1) and its slope w′(1/λ − 1) − w λ′/λ².
    fn at(law: WallMobility, g: f64) -> Self {
        let (w, dw) = (taper(g), taper_slope(g));
        let (ln, dln) = law.normal_with_slope(g);
        let (lp, dlp) = (law.parallel(g), law.parallel_slope(g));
        Self {
            normal: w * (1.0 / ln - 1.0),
            parallel: w * (1.0 / lp - 1.0),
            normal_slope: dw * (1.0 / ln - 1.0) - w * dln / (ln * ln),
            parallel_slope: dw * (1.0 / lp - 1.0) - w * dlp / (lp * lp),
        }
    }
}

impl WallDrag {
    /// No wall within range.
    pub const BULK: Self = Self {
        axes: [
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
        ],
        factors: [1.0; 3],
        divergence: Vec3::new(0.0, 0.0, 0.0),
    };

    /// Whether the drag is the bulk's (no wall within range).
    pub fn is_bulk(&self) -> bool {
        self.factors == [1.0; 3]
    }

    /// M v = Σ_d e_d (e_d · v)/k_d.
    pub fn mobility_times(&self, v: &Vec3) -> Vec3 {
        let mut out = Vec3::zeros();
        for (e, k) in self.axes.iter().zip(self.factors) {
            out += e * (e.dot(v) / k);
        }
        out
    }

    /// The drag of a sphere of radius `a` (m) whose walls within range are at the gaps
    /// and unit normals `walls` (gap h = centre distance − a, m; the normal from the
    /// centre towards the wall, as [`crate::walls::WallContact::normal`], so that ∇h =
    /// −n), with the correction `law`. One wall: the axes are its normal and two tangents;
    /// several: the principal axes of the superposed resistance tensor.
    pub fn new(law: WallMobility, a: f64, walls: &[(f64, Vec3)]) -> Self {
        let near = |(h, _): &&(f64, Vec3)| *h < RANGE * a;
        let in_range: usize = walls.iter().filter(near).count();
        if law == WallMobility::Off || in_range == 0 {
            return Self::BULK;
        }
        let mut drag = if in_range == 1 {
            let (h, n) = *walls.iter().find(near).unwrap_or(&walls[0]);
            let inc = Increment::at(law, h / a);
            let (t1, t2) = tangents(&n);
            Self {
                axes: [n, t1, t2],
                factors: [1.0 + inc.normal, 1.0 + inc.parallel, 1.0 + inc.parallel],
                divergence: Vec3::zeros(),
            }
        } else {
            let mut r = nalgebra::Matrix3::<f64>::identity();
            for &(h, n) in walls.iter().filter(near) {
                let inc = Increment::at(law, h / a);
                let nn = n * n.transpose();
                r += nn * inc.normal + (nalgebra::Matrix3::identity() - nn) * inc.parallel;
            }
            let eig = r.symmetric_eigen();
            let c = |k: usize| Vec3::from(eig.eigenvectors.column(k));
            Self {
                axes: [c(0), c(1), c(2)],
                // the tensor is I plus positive semi-definite terms: every factor ≥ 1
                factors: [0, 1, 2].map(|k| eig.eigenvalues[k].max(1.0)),
                divergence: Vec3::zeros(),
            }
        };
        drag.divergence = walls
            .iter()
            .filter(near)
            .map(|&(h, n)| drag.divergence_of(Increment::at(law, h / a), &n) / a)
            .sum();
        drag
    }

    /// One wall's part of a ∇·M, times a: M P M n with P = k⊥′ n nᵀ + k∥′ (I − n nᵀ)
    /// (module docs, **Drift**), i.e. k⊥′ (Mn)(n·Mn) + k∥′ (M(Mn) − (Mn)(n·Mn)).
    fn divergence_of(&self, inc: Increment, n: &Vec3) -> Vec3 {
        let mn = self.mobility_times(n);
        let nmn = n.dot(&mn);
        mn * (inc.normal_slope * nmn) + (self.mobility_times(&mn) - mn * nmn) * inc.parallel_slope
    }
}

/// Two unit vectors completing the unit `n` to an orthonormal basis.
fn tangents(n: &Vec3) -> (Vec3, Vec3) {
    let helper = if n.x.abs() < 0.9 {
        Vec3::new(1.0, 0.0, 0.0)
    } else {
        Vec3::new(0.0, 1.0, 0.0)
    };
    let t1 = n.cross(&helper).normalize();
    (t1, n.cross(&t1))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brenner's series against the values of his 1961 table (1/λ⊥ at α = 0.5 … 3,
    /// h/a = cosh α − 1; printed to 5 figures, so tolerance 1e-4 relative). Fails if the
    /// series is cut early or a factor of a term is changed.
    #[test]
    fn brenner_series_matches_his_table() {
        for (alpha, beta) in [
            (0.5, 9.2518),
            (1.0, 3.0361),
            (1.5, 1.8375),
            (2.0, 1.4129),
            (2.5, 1.2220),
            (3.0, 1.1253),
        ] {
            let g = f64::cosh(alpha) - 1.0;
            let got = 1.0 / brenner_normal(g);
            assert!((got / beta - 1.0).abs() < 1e-4, "alpha {alpha}: {got}");
        }
    }

    /// λ⊥ at h/a = 0.1, 1, 10 (hand-checked sums of the series: 0.087266, 0.470470,
    /// 0.898067; tolerance 1e-5 relative, the digits given) and Bevan–Prieve there
    /// (0.26/2.96, 8/17, 620/692 by hand, to round-off), within 1.5 % of the series at
    /// every gap from 1e-3 to 1e3; both → h/a at contact (the lubrication limit, λ⊥ a/h
    /// within 0.3 % at h/a = 1e-3, where the next term (h/a) ln(a/h)/5 is 0.14 %) and →
    /// 1 − 9a/8z far away (within 1e-3 relative at h/a = 100, the next term ~ (a/z)³).
    #[test]
    fn normal_corrections_at_hand_checked_gaps() {
        for (g, want) in [
            (0.1, 0.087_266_45),
            (1.0, 0.470_469_66),
            (10.0, 0.898_066_54),
        ] {
            assert!((brenner_normal(g) / want - 1.0).abs() < 1e-5, "g {g}");
        }
        for (g, want) in [(0.1, 0.26 / 2.96), (1.0, 8.0 / 17.0), (10.0, 620.0 / 692.0)] {
            assert!((bevan_prieve_normal(g) / want - 1.0).abs() < 1e-14, "g {g}");
        }
        for k in 0..=60 {
            let g = 10f64.powf(-3.0 + 0.1 * k as f64);
            let (b, p) = (brenner_normal(g), bevan_prieve_normal(g));
            assert!((p / b - 1.0).abs() < 0.015, "g {g}: {p} vs {b}");
        }
        for f in [brenner_normal, bevan_prieve_normal] {
            assert!((f(1e-3) / 1e-3 - 1.0).abs() < 3e-3);
            let far = 1.0 - 9.0 / (8.0 * 101.0);
            assert!((f(100.0) / far - 1.0).abs() < 1e-3);
        }
        // far beyond the series' reach, the Lorentz limit
        assert!((brenner_normal(1e7) - 1.0).abs() < 2e-7);
    }

    /// λ∥: Faxén at h/a = 1 (1 − 9/32 + 1/64 − 45/4096 − 1/512 = 0.72143555 by hand) and
    /// → 1 far away; GCB at h/a = 1e-3 (1/(8/15 · ln 1000 + 0.9588) = 0.2153810); continuous
    /// at the join (1e-12), where both forms are evaluated on either side; monotonic in
    /// the gap.
    #[test]
    fn parallel_correction_joins_gcb_to_faxen() {
        assert!((parallel(1.0) - 0.721_435_546_875).abs() < 1e-12);
        assert!((parallel(1e-3) - 0.215_380_950_3).abs() < 1e-9);
        assert!((parallel(1e4) - 1.0).abs() < 1e-4);
        let gcb = 1.0 / (-(8.0 / 15.0) * PARALLEL_JOIN.ln() + 0.9588);
        let s = 1.0 / (1.0 + PARALLEL_JOIN);
        let faxen =
            1.0 - 9.0 / 16.0 * s + s.powi(3) / 8.0 - 45.0 / 256.0 * s.powi(4) - s.powi(5) / 16.0;
        assert!((gcb - faxen).abs() < 1e-12, "{gcb} vs {faxen}");
        assert!((parallel(PARALLEL_JOIN * (1.0 - 1e-12)) - parallel(PARALLEL_JOIN)).abs() < 1e-11);
        let mut last = 0.0;
        for k in 0..=500 {
            let l = parallel(10f64.powf(-3.0 + 0.01 * k as f64));
            assert!(l > last, "not monotonic at step {k}");
            last = l;
        }
    }

    /// The floor, the taper and the superposition: below MIN_GAP the factors are those at
    /// the floor; the taper is 1 at RANGE/2, 0 at RANGE and ½ midway; one wall gives
    /// factors (1/λ⊥, 1/λ∥, 1/λ∥) along (n, t, t) with orthonormal axes; two facing walls
    /// at the same gap give twice the increments; off and out-of-range walls give the bulk.
    #[test]
    fn wall_drag_floor_taper_and_superposition() {
        let law = WallMobility::Brenner;
        assert_eq!(law.normal(1e-6), law.normal(MIN_GAP));
        assert_eq!(law.normal(-0.5), law.normal(MIN_GAP));
        assert_eq!(taper(0.5 * RANGE), 1.0);
        assert_eq!(taper(RANGE), 0.0);
        assert!((taper(0.75 * RANGE) - 0.5).abs() < 1e-15);
        let a = 2.5e-7;
        let n = Vec3::new(0.0, 0.6, -0.8);
        let one = WallDrag::new(law, a, &[(0.5 * a, n)]);
        assert!((one.factors[0] - 1.0 / brenner_normal(0.5)).abs() < 1e-12);
        assert!((one.factors[1] - 1.0 / parallel(0.5)).abs() < 1e-12);
        assert_eq!(one.factors[1], one.factors[2]);
        for i in 0..3 {
            for j in 0..3 {
                let d = one.axes[i].dot(&one.axes[j]);
                assert!((d - if i == j { 1.0 } else { 0.0 }).abs() < 1e-14);
            }
        }
        let two = WallDrag::new(law, a, &[(0.5 * a, n), (0.5 * a, -n)]);
        let mut f = two.factors;
        f.sort_by(f64::total_cmp);
        let (dn, dt) = (one.factors[0] - 1.0, one.factors[1] - 1.0);
        assert!((f[0] - (1.0 + 2.0 * dt)).abs() < 1e-12 && (f[1] - f[0]).abs() < 1e-12);
        assert!((f[2] - (1.0 + 2.0 * dn)).abs() < 1e-12);
        assert!(WallDrag::new(WallMobility::Off, a, &[(0.5 * a, n)]).is_bulk());
        assert!(WallDrag::new(law, a, &[(RANGE * a, n)]).is_bulk());
    }

    /// The slopes: Brenner's term-by-term derivative against the series differentiated
    /// numerically in 50-digit arithmetic (mpmath's `diff` of the same sum: dλ⊥/dg =
    /// 0.995508524568, 0.775070835115, 0.243167749403, 0.00920829997197,
    /// 1.10269092098e-4, 1.12275187859e-6 at h/a = 1e-3, 0.1, 1, 10, 100, 1000; within
    /// 1e-8 relative), and to 1e-5 against central differences of `brenner_normal` from
    /// 1e-3 to 100 (step 1e-4 of the gap: truncation ~1e-8; round-off in the difference,
    /// up to 1e-6 at h/a = 1000 where λ⊥ − 1 is summed with a 3-digit cancellation, is why
    /// the far gaps use the reference values); Bevan–Prieve's quotient rule, both forms of
    /// λ∥ (away from the join, where the slope jumps) and the taper against central
    /// differences, within 1e-6 relative (of the slope's scale for the taper), at gaps from
    /// 1e-3 to 1e3; the floor and `off` give 0. Checked to fail with the coth α · S part
    /// of Brenner's slope dropped.
    #[test]
    fn slopes_match_reference_values_and_differences() {
        let fd = |f: &dyn Fn(f64) -> f64, g: f64| {
            let d = 1e-4 * g;
            (f(g + d) - f(g - d)) / (2.0 * d)
        };
        for (g, want) in [
            (1e-3, 0.995_508_524_567_772_3),
            (0.1, 0.775_070_835_114_957_7),
            (1.0, 0.243_167_749_402_779_6),
            (10.0, 0.009_208_299_971_969_566),
            (100.0, 1.102_690_920_982_807e-4),
            (1000.0, 1.122_751_878_590_124_5e-6),
        ] {
            let got = brenner_normal_with_slope(g).1;
            assert!(
                (got / want - 1.0).abs() < 1e-8,
                "brenner g {g}: {got} vs {want}"
            );
        }
        for k in 0..=60 {
            let g = 10f64.powf(-3.0 + 0.1 * k as f64);
            let (b, db) = brenner_normal_with_slope(g);
            assert_eq!(b.to_bits(), brenner_normal(g).to_bits());
            if g <= 100.0 {
                let want = fd(&brenner_normal, g);
                assert!(
                    (db / want - 1.0).abs() < 1e-5,
                    "brenner g {g}: {db} vs {want}"
                );
            }
            let want = fd(&bevan_prieve_normal, g);
            let got = bevan_prieve_normal_slope(g);
            assert!((got / want - 1.0).abs() < 1e-6, "bp g {g}: {got} vs {want}");
            if (g / PARALLEL_JOIN - 1.0).abs() > 1e-3 {
                let (got, want) = (parallel_slope(g), fd(&parallel, g));
                assert!((got / want - 1.0).abs() < 1e-6, "parallel g {g}");
            }
        }
        for g in [10.5, 12.0, 15.0, 18.0, 19.9] {
            let (got, want) = (taper_slope(g), fd(&taper, g));
            assert!(
                (got - want).abs() < 1e-6 * 0.3,
                "taper g {g}: {got} vs {want}"
            );
        }
        assert_eq!(taper_slope(5.0), 0.0);
        assert_eq!(taper_slope(25.0), 0.0);
        for law in [WallMobility::Brenner, WallMobility::BevanPrieve] {
            assert_eq!(law.normal_with_slope(0.5 * MIN_GAP).1, 0.0);
            assert_eq!(law.parallel_slope(0.5 * MIN_GAP), 0.0);
        }
        assert_eq!(WallMobility::Off.normal_with_slope(0.3), (1.0, 0.0));
        assert_eq!(WallMobility::Off.parallel_slope(0.3), 0.0);
        let (l, dl) = brenner_normal_with_slope(2e6);
        assert!((l - (1.0 - 9.0 / (8.0 * (1.0 + 2e6)))).abs() < 1e-15 && dl > 0.0);
    }

    /// ∇·M of [`WallDrag::new`] against central differences of the tensor M = R⁻¹ at
    /// shifted centres (step 1e-6 a; tolerance 1e-6 of |∇·M|): plane walls given as a
    /// point and the unit normal into the fluid, the contact normal (centre → wall) their
    /// negative. One wall at h = 0.3a (both laws) and in the taper (h = 14a); two facing
    /// walls (h = 0.4a, 1.1a: the normal slopes of both, opposite signs); a floor and a side
    /// wall (h = 0.5a, 0.8a: the parallel slope's part). One wall's divergence is −λ⊥′/a
    /// along its contact normal (away from the wall), and none in the bulk.
    #[test]
    fn divergence_matches_differences_of_the_mobility() {
        let a = 5e-7;
        let drag_at = |law: WallMobility, planes: &[(Vec3, Vec3)], r: &Vec3| {
            let walls: Vec<(f64, Vec3)> = planes
                .iter()
                .map(|(p0, nu)| ((r - p0).dot(nu) - a, -nu))
                .collect();
            WallDrag::new(law, a, &walls)
        };
        let matrix = |d: &WallDrag| {
            let mut m = nalgebra::Matrix3::<f64>::zeros();
            for (e, k) in d.axes.iter().zip(d.factors) {
                m += e * e.transpose() / k;
            }
            m
        };
        let z = Vec3::z();
        let x = Vec3::x();
        let cases = [
            (
                WallMobility::BevanPrieve,
                vec![(Vec3::zeros(), z)],
                z * 1.3 * a,
            ),
            (WallMobility::Brenner, vec![(Vec3::zeros(), z)], z * 1.3 * a),
            (
                WallMobility::Brenner,
                vec![(Vec3::zeros(), z)],
                z * 15.0 * a,
            ),
            (
                WallMobility::BevanPrieve,
                vec![(Vec3::zeros(), z), (z * 3.5 * a, -z)],
                z * 1.4 * a,
            ),
            (
                WallMobility::Brenner,
                vec![(Vec3::zeros(), z), (z * 3.5 * a, -z)],
                z * 1.4 * a,
            ),
            (
                WallMobility::BevanPrieve,
                vec![(Vec3::zeros(), z), (Vec3::zeros(), x)],
                Vec3::new(1.8 * a, 0.0, 1.5 * a),
            ),
        ];
        for (i, (law, planes, r)) in cases.iter().enumerate() {
            let got = drag_at(*law, planes, r).divergence;
            let d = 1e-6 * a;
            let mut want = Vec3::zeros();
            for j in 0..3 {
                let e = Vec3::from_fn(|k, _| if k == j { d } else { 0.0 });
                let dm = matrix(&drag_at(*law, planes, &(r + e)))
                    - matrix(&drag_at(*law, planes, &(r - e)));
                want += Vec3::from(dm.column(j)) / (2.0 * d);
            }
            assert!(
                (got - want).norm() < 1e-6 * want.norm(),
                "case {i}: {got:?} vs {want:?}"
            );
        }
        let one = drag_at(WallMobility::Brenner, &cases[1].1, &cases[1].2);
        let slope = WallMobility::Brenner.normal_with_slope(0.3).1;
        assert!((one.divergence - z * (slope / a)).norm() < 1e-12 * slope / a);
        assert_eq!(WallDrag::BULK.divergence, Vec3::zeros());
        assert_eq!(
            drag_at(WallMobility::Brenner, &cases[0].1, &(z * 25.0 * a)).divergence,
            Vec3::zeros()
        );
    }

    /// Names: each variant reads back from its name; an unknown name is an error naming
    /// `wall_mobility` and the valid names.
    #[test]
    fn names_round_trip_and_unknown_is_an_error() {
        for w in [
            WallMobility::Off,
            WallMobility::Brenner,
            WallMobility::BevanPrieve,
        ] {
            assert_eq!(WallMobility::try_from(String::from(w)).unwrap(), w);
        }
        let e = WallMobility::try_from("faxen".to_string())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("wall_mobility") && e.contains("bevan_prieve"),
            "{e}"
        );
    }
}
