//! Van der Waals (Hamaker) interaction, SPEC §2.1, non-retarded.
//!
//! Derjaguin form (D ≪ a), with R the Derjaguin radius of [`PairGeometry`]:
//! W = −A R/(6D), F = −A R/(6D²) (sphere–sphere R = a1a2/(a1+a2), sphere–plate R = a).
//!
//! Full Hamaker (1937) form, in centre distance r = D + a1 + a2 for two spheres:
//! W = −A/6 [2a1a2/(r²−(a1+a2)²) + 2a1a2/(r²−(a1−a2)²) + ln((r²−(a1+a2)²)/(r²−(a1−a2)²))],
//! which for a1 = a2 is SPEC's equal-sphere form, and for a sphere and a plate
//! W = −A/6 [a/D + a/(D+2a) + ln(D/(D+2a))] (SPEC, corrected).
//! Both brackets are g(x) = x/2 + x/(2(1−x)) + ln(1−x) of one variable,
//! x = 4a1a2/((D+2a1)(D+2a2)) for two spheres and x = 2a/(D+2a) for a plate. The three
//! terms of g cancel to O(x³) at large D (g = Σ_{k≥3} (1/2 − 1/k) xᵏ, so W → the London
//! limits −16A a1³a2³/(9r⁶) and −2Aa³/(9D³)); g is summed as that series for small x to
//! stay accurate. The forces are the exact derivatives, free of cancellation:
//! F = −(32/3) A (a1a2)³ r / [D(D+2a1+2a2)(D+2a1)(D+2a2)]² and F = −(2/3) A a³/(D(D+2a))².

use serde::{Deserialize, Serialize};

use super::{PairGeometry, SurfaceForce};
use crate::error::{Check, Result};

/// Which form of the Hamaker sphere interaction to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HamakerForm {
    /// Derjaguin approximation, valid for D ≪ a.
    Derjaguin,
    /// The full Hamaker expression, valid at any D.
    Full,
}

/// Non-retarded van der Waals interaction of a sphere pair or a sphere and a plate,
/// defined for D > 0 (it diverges at contact; [`super::Combined`] clamps it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VanDerWaals {
    hamaker: f64,
    geometry: PairGeometry,
    form: HamakerForm,
}

impl VanDerWaals {
    /// A law with Hamaker constant `hamaker` A (J, finite; positive = attraction).
    pub fn new(hamaker: f64, geometry: PairGeometry, form: HamakerForm) -> Result<Self> {
        let hamaker = Check::new("Hamaker constant", "J", hamaker).finite()?;
        Ok(Self {
            hamaker,
            geometry,
            form,
        })
    }

    /// The Hamaker constant A, J.
    pub fn hamaker(&self) -> f64 {
        self.hamaker
    }

    /// The pair geometry.
    pub fn geometry(&self) -> PairGeometry {
        self.geometry
    }

    /// The form used.
    pub fn form(&self) -> HamakerForm {
        self.form
    }
}

/// Below this x the bracket g(x) is summed as its series; at x = 0.25 the closed form
/// loses only ~1e-14 relative to cancellation.
const SERIES_LIMIT: f64 = 0.25;
/// Last power of the series: 0.25^31 ≪ 1e-16 · 0.25³/6.
const SERIES_TERMS: u32 = 30;

/// g(x) = x/2 + x/(2(1−x)) + ln(1−x) with `one_minus_x` = 1 − x computed by the caller
/// without cancellation.
fn hamaker_bracket(x: f64, one_minus_x: f64) -> f64 {
    if x < SERIES_LIMIT {
        // g = x³ Σ_{k=3..} (1/2 − 1/k) x^{k−3}, by Horner.
        let series = (3..=SERIES_TERMS)
            .rev()
            .fold(0.0, |acc, k| acc * x + (0.5 - 1.0 / f64::from(k)));
        series * x * x * x
    } else {
        0.5 * x + 0.5 * x / one_minus_x + one_minus_x.ln()
    }
}

impl SurfaceForce for VanDerWaals {
    fn energy(&self, d: f64) -> f64 {
        let a_h = self.hamaker;
        match (self.form, self.geometry) {
            (HamakerForm::Derjaguin, g) => -a_h * g.effective_radius() / (6.0 * d),
            (HamakerForm::Full, PairGeometry::SphereSphere { a1, a2 }) => {
                let q = (d + 2.0 * a1) * (d + 2.0 * a2);
                let x = 4.0 * a1 * a2 / q;
                let one_minus_x = d * (d + 2.0 * (a1 + a2)) / q;
                -a_h / 6.0 * hamaker_bracket(x, one_minus_x)
            }
            (HamakerForm::Full, PairGeometry::SpherePlate { a }) => {
                let x = 2.0 * a / (d + 2.0 * a);
                let one_minus_x = d / (d + 2.0 * a);
                -a_h / 6.0 * hamaker_bracket(x, one_minus_x)
            }
        }
    }

    fn force(&self, d: f64) -> f64 {
        let a_h = self.hamaker;
        match (self.form, self.geometry) {
            (HamakerForm::Derjaguin, g) => -a_h * g.effective_radius() / (6.0 * d * d),
            (HamakerForm::Full, PairGeometry::SphereSphere { a1, a2 }) => {
                let r = d + a1 + a2;
                let pq = d * (d + 2.0 * (a1 + a2)) * (d + 2.0 * a1) * (d + 2.0 * a2);
                let p = a1 * a2;
                -32.0 / 3.0 * a_h * p * p * p * r / (pq * pq)
            }
            (HamakerForm::Full, PairGeometry::SpherePlate { a }) => {
                let s = d * (d + 2.0 * a);
                -2.0 / 3.0 * a_h * a * a * a / (s * s)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const A: f64 = 1e-20;

    fn law(geometry: PairGeometry, form: HamakerForm) -> VanDerWaals {
        VanDerWaals::new(A, geometry, form).unwrap()
    }

    fn pp(a1: f64, a2: f64) -> PairGeometry {
        PairGeometry::sphere_sphere(a1, a2).unwrap()
    }

    fn pw(a: f64) -> PairGeometry {
        PairGeometry::sphere_plate(a).unwrap()
    }

    /// Central difference of −dW/dD with step 1e-4 D (truncation ~1e-8 relative).
    fn numerical_force(l: &VanDerWaals, d: f64) -> f64 {
        let h = 1e-4 * d;
        -(l.energy(d + h) - l.energy(d - h)) / (2.0 * h)
    }

    /// W(D) = ∫_D^∞ F dD' by Simpson's rule in t = ln(D'/D) over [0, 60]: an estimate
    /// independent of the energy formula (it uses only the cancellation-free force).
    fn integrated_energy(l: &VanDerWaals, d: f64) -> f64 {
        let (n, t_max) = (20_000, 60.0);
        let h = t_max / f64::from(n);
        let f = |i: u32| {
            let x = d * (f64::from(i) * h).exp();
            l.force(x) * x
        };
        let inner: f64 = (1..n)
            .map(|i| if i % 2 == 1 { 4.0 } else { 2.0 } * f(i))
            .sum();
        h / 3.0 * (f(0) + inner + f(n))
    }

    #[test]
    fn derjaguin_hand_values() {
        // a1 = 1 µm, a2 = 3 µm: R = 0.75 µm; D = 10 nm:
        // W = −1e-20·0.75e-6/(6·1e-8) = −1.25e-19 J, F = W/D = −1.25e-11 N (exact arithmetic).
        let l = law(pp(1e-6, 3e-6), HamakerForm::Derjaguin);
        assert_relative_eq!(l.energy(1e-8), -1.25e-19, max_relative = 1e-14);
        assert_relative_eq!(l.force(1e-8), -1.25e-11, max_relative = 1e-14);
        // Plate, a = 2 µm: W = −1e-20·2e-6/(6e-8) = −3.333…e-19 J.
        let l = law(pw(2e-6), HamakerForm::Derjaguin);
        assert_relative_eq!(l.energy(1e-8), -1e-20 * 2e-6 / 6e-8, max_relative = 1e-14);
    }

    #[test]
    fn full_hand_values() {
        // 40-digit evaluation (mpmath) of the Hamaker expressions, a1 = 1 µm, a2 = 3 µm,
        // D = 10 nm: W = −1.1731168795961117e-19 J, F = −1.2334761863583822e-11 N;
        // plate a = 2 µm, D = 10 nm: W = −3.2417465281650069e-19 J.
        // Tolerance 1e-13: a few roundings of double arithmetic.
        let l = law(pp(1e-6, 3e-6), HamakerForm::Full);
        assert_relative_eq!(
            l.energy(1e-8),
            -1.173_116_879_596_111_7e-19,
            max_relative = 1e-13
        );
        assert_relative_eq!(
            l.force(1e-8),
            -1.233_476_186_358_382_2e-11,
            max_relative = 1e-13
        );
        let l = law(pw(2e-6), HamakerForm::Full);
        assert_relative_eq!(
            l.energy(1e-8),
            -3.241_746_528_165_007e-19,
            max_relative = 1e-13
        );
    }

    #[test]
    fn full_sphere_sphere_reduces_to_spec_equal_sphere_form() {
        let a = 1e-6;
        let spec = |d: f64| {
            let p = d * (d + 4.0 * a);
            -A / 6.0
                * (2.0 * a * a / p + 2.0 * a * a / (p + 4.0 * a * a) + (p / (p + 4.0 * a * a)).ln())
        };
        let l = law(pp(a, a), HamakerForm::Full);
        for d in [1e-3 * a, 0.1 * a, a, 3.0 * a] {
            assert_relative_eq!(l.energy(d), spec(d), max_relative = 1e-12);
        }
        // At D = 10 a the literal SPEC form itself cancels to ~1e-11 relative.
        assert_relative_eq!(l.energy(10.0 * a), spec(10.0 * a), max_relative = 1e-9);
    }

    #[test]
    fn full_form_accurate_at_large_and_small_separation() {
        let a = 1e-6;
        let l = law(pp(a, a), HamakerForm::Full);
        // D = 10 a: x = 4a²/(12a)² = 1/36, g(1/36) = 3.7262079068526843e-6 (mpmath),
        // W = −A g/6 = −6.2103465114211406e-27 J.
        assert_relative_eq!(
            l.energy(10.0 * a),
            -6.210_346_511_421_141e-27,
            max_relative = 1e-13
        );
        // D = 1e-3 a: W = −8.2244337759438230e-19 J (mpmath).
        assert_relative_eq!(
            l.energy(1e-3 * a),
            -8.224_433_775_943_823e-19,
            max_relative = 1e-13
        );
        // Against the integral of the force, for both geometries and both regimes;
        // Simpson's rule with 2e4 panels is good to ~1e-11.
        for g in [pp(a, 2.0 * a), pw(a)] {
            let l = law(g, HamakerForm::Full);
            for d in [1e-3 * a, 10.0 * a] {
                assert_relative_eq!(l.energy(d), integrated_energy(&l, d), max_relative = 1e-10);
            }
        }
    }

    #[test]
    fn full_form_reaches_london_limit_without_cancellation() {
        // D = 1000 a: x ≈ 4e-6, the closed form of g would lose every digit here.
        // W → −16A a1³a2³/(9r⁶) (pp, relative correction O(a1a2/r²) ≈ 1e-6) and
        // −2Aa³/(9D³) (pw, relative correction ≈ −6a/D = −3e-3).
        let (a1, a2): (f64, f64) = (1e-6, 2e-6);
        let d = 1000.0 * a2;
        let r = d + a1 + a2;
        let london = -16.0 * A * (a1 * a2).powi(3) / (9.0 * r.powi(6));
        assert_relative_eq!(
            law(pp(a1, a2), HamakerForm::Full).energy(d),
            london,
            max_relative = 1e-5
        );
        let london_plate = -2.0 * A * a1.powi(3) / (9.0 * d.powi(3));
        assert_relative_eq!(
            law(pw(a1), HamakerForm::Full).energy(d),
            london_plate,
            max_relative = 5e-3
        );
    }

    #[test]
    fn derjaguin_approaches_full_form_at_small_separation() {
        // Full/Derjaguin at D = ε a, ε = 1e-3 (mpmath), matching the expansions
        // equal spheres: energy 1 + 2ε(3/8 + ln ε) → 0.98693205, force 1 − 2ε → 0.99800244;
        // plate: energy 1 + ε(1/2 + ln(ε/2)) → 0.99289835, force 1 − ε → 0.99900075.
        // At D = 1e-3 a the energy differs by 1.3 % (pp; 0.7 % pw; the ln term), the force
        // by 0.2 % (0.1 %). Tolerance 1e-12: double rounding of ratios of exact forms.
        let a = 1e-6;
        let d = 1e-3 * a;
        let cases = [
            (pp(a, a), 0.986_932_053_113_258_8, 0.998_002_435_158_205_5),
            (pw(a), 0.992_898_347_790_353_8, 0.999_000_749_500_312_3),
        ];
        for (g, energy_ratio, force_ratio) in cases {
            let (full, derj) = (law(g, HamakerForm::Full), law(g, HamakerForm::Derjaguin));
            assert_relative_eq!(
                full.energy(d) / derj.energy(d),
                energy_ratio,
                max_relative = 1e-12
            );
            assert_relative_eq!(
                full.force(d) / derj.force(d),
                force_ratio,
                max_relative = 1e-12
            );
        }
    }

    #[test]
    fn force_is_minus_energy_gradient() {
        for form in [HamakerForm::Derjaguin, HamakerForm::Full] {
            for g in [pp(1e-6, 2.5e-6), pw(2.1e-6)] {
                let l = law(g, form);
                for d in [0.3e-9, 5e-9, 1e-7, 3e-6, 3e-5] {
                    assert_relative_eq!(l.force(d), numerical_force(&l, d), max_relative = 1e-6);
                }
            }
        }
    }

    #[test]
    fn symmetric_in_the_order_of_the_spheres() {
        for form in [HamakerForm::Derjaguin, HamakerForm::Full] {
            let (l12, l21) = (law(pp(1e-6, 3e-6), form), law(pp(3e-6, 1e-6), form));
            for d in [1e-9, 1e-6, 1e-4] {
                assert_relative_eq!(l12.energy(d), l21.energy(d), max_relative = 1e-15);
                assert_relative_eq!(l12.force(d), l21.force(d), max_relative = 1e-15);
            }
        }
    }

    #[test]
    fn attractive_for_positive_hamaker_and_sign_follows_a() {
        let l = law(pw(1e-6), HamakerForm::Full);
        assert!(l.force(1e-9) < 0.0 && l.energy(1e-9) < 0.0);
        let r = VanDerWaals::new(-A, pw(1e-6), HamakerForm::Full).unwrap();
        assert_eq!(r.force(1e-9), -l.force(1e-9));
    }

    #[test]
    fn non_finite_hamaker_is_rejected() {
        let msg = VanDerWaals::new(f64::NAN, pw(1e-6), HamakerForm::Full)
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("Hamaker constant") && msg.contains(" J "),
            "{msg}"
        );
    }
}
