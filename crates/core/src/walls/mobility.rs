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
//! the wall), so a free sphere carried by a flow near a wall moves at λ·u. Not included:
//! the drift kT ∇·(1/γ) that steps much longer than m/γ need where the mobility varies
//! (without it the density near a wall is biased towards it over long times; short-lag
//! diffusivities are unaffected).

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
    // far beyond any range (z/a > 1e6) the series' terms overflow before they vanish
    if h_over_a > 1e6 {
        return 1.0 - 9.0 / (8.0 * (1.0 + h_over_a));
    }
    // arccosh(1 + g) = ln(1 + g + √(g(2 + g))), without the cancellation of cosh⁻¹ near 1
    let alpha = (h_over_a + (h_over_a * (2.0 + h_over_a)).sqrt()).ln_1p();
    let (s1, s2) = (alpha.sinh(), (2.0 * alpha).sinh());
    let mut sum = 0.0;
    for n in 1..100_000 {
        let k = 2.0 * n as f64 + 1.0;
        let nf = n as f64;
        let num = 2.0 * (k * alpha).sinh() + k * s2;
        let sh = (0.5 * k * alpha).sinh();
        let den = 4.0 * sh * sh - k * k * s1 * s1;
        let term = nf * (nf + 1.0) / ((2.0 * nf - 1.0) * (2.0 * nf + 3.0)) * (num / den - 1.0);
        sum += term;
        if term.abs() <= 1e-16 * sum.abs() {
            break;
        }
    }
    1.0 / (4.0 / 3.0 * s1 * sum)
}

/// λ⊥ of Bevan & Prieve (2000) at the gap ratio g = h/a ≥ 0: (6g² + 2g)/(6g² + 9g + 2).
pub fn bevan_prieve_normal(g: f64) -> f64 {
    (6.0 * g * g + 2.0 * g) / (6.0 * g * g + 9.0 * g + 2.0)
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

/// The taper of a wall's correction at the gap ratio g: 1 up to RANGE/2, a cubic
/// smoothstep to 0 at RANGE (continuous with its derivative).
pub fn taper(g: f64) -> f64 {
    let t = ((g - 0.5 * RANGE) / (0.5 * RANGE)).clamp(0.0, 1.0);
    1.0 - t * t * (3.0 - 2.0 * t)
}

/// A particle's translational drag relative to the bulk γ, as its principal axes `axes`
/// (orthonormal) and factors `factors` (≥ 1): the drag tensor is γ Σ_d k_d e_d e_dᵀ. The
/// bulk is the identity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallDrag {
    /// Principal axes (unit vectors).
    pub axes: [Vec3; 3],
    /// Drag factors 1/λ along each axis.
    pub factors: [f64; 3],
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
    };

    /// Whether the drag is the bulk's (no wall within range).
    pub fn is_bulk(&self) -> bool {
        self.factors == [1.0; 3]
    }

    /// The drag of a sphere of radius `a` (m) whose walls within range are at the gaps
    /// and unit normals `walls` (gap h = centre distance − a, m; any direction sign), with
    /// the correction `law`. One wall: the axes are its normal and two tangents; several:
    /// the principal axes of the superposed resistance tensor.
    pub fn new(law: WallMobility, a: f64, walls: &[(f64, Vec3)]) -> Self {
        let increment = |h: f64| {
            let g = h / a;
            let w = taper(g);
            (
                w * (1.0 / law.normal(g) - 1.0),
                w * (1.0 / law.parallel(g) - 1.0),
            )
        };
        let in_range: usize = walls.iter().filter(|(h, _)| *h < RANGE * a).count();
        if law == WallMobility::Off || in_range == 0 {
            return Self::BULK;
        }
        if in_range == 1 {
            let (h, n) = *walls.iter().find(|(h, _)| *h < RANGE * a).unwrap();
            let (dn, dt) = increment(h);
            let (t1, t2) = tangents(&n);
            return Self {
                axes: [n, t1, t2],
                factors: [1.0 + dn, 1.0 + dt, 1.0 + dt],
            };
        }
        let mut r = nalgebra::Matrix3::<f64>::identity();
        for &(h, n) in walls.iter().filter(|(h, _)| *h < RANGE * a) {
            let (dn, dt) = increment(h);
            let nn = n * n.transpose();
            r += nn * dn + (nalgebra::Matrix3::identity() - nn) * dt;
        }
        let eig = r.symmetric_eigen();
        let c = |k: usize| Vec3::from(eig.eigenvectors.column(k));
        Self {
            axes: [c(0), c(1), c(2)],
            // the tensor is I plus positive semi-definite terms: every factor ≥ 1
            factors: [0, 1, 2].map(|k| eig.eigenvalues[k].max(1.0)),
        }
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
