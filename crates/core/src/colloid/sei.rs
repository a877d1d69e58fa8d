//! Surface element integration (SEI; Bhattacharjee & Elimelech, J. Colloid Interface Sci.
//! 193, 273, 1997; for two spheres Bhattacharjee, Chen & Elimelech, Colloids Surf. A 165,
//! 143, 2000): the interaction of curved bodies as the sum of the plate–plate energies
//! E(h) per unit area of opposing surface elements, signed by which way each element
//! faces, instead of Derjaguin's D ≪ a approximation.
//!
//! Along the line of centres (z) at lateral distance r, with s_k = √(a_k² − r²):
//! - sphere–plate: U(D) = ∫₀^a 2πr [E(D + a − s) − E(D + a + s)] dr (the near and the far
//!   hemisphere);
//! - two spheres (r ≤ a_m = min(a1, a2)), with g = D + a1 + a2:
//!   U(D) = ∫₀^{a_m} 2πr [E(g − s1 − s2) − E(g − s1 + s2) − E(g + s1 − s2) + E(g + s1 + s2)] dr;
//!
//! and F = −dU/dD is the same integral of the disjoining pressure Π = −dE/dh, since every
//! local gap moves with D. Plate–plate laws: van der Waals E = −A/(12π h²), and the
//! exponential laws E = C e^{−κh}: the double layer (linear superposition,
//! C = 2 ε0 εr κ (kT/e)² Y1 Y2 with the plate potentials Y = 4 tanh(eψ/4kT)) and Lewis
//! acid–base (C = ΔG_AB e^{D0/λ}, κ = 1/λ).
//!
//! For a sphere and a plate both integrals are closed: van der Waals gives Hamaker's exact
//! sphere–plate energy ([`super::vdw`], full form), and an exponential law
//! U = 2πC [e^{−κD} (a/κ − 1/κ²) + e^{−κ(D+2a)} (a/κ + 1/κ²)], F = κU, which tends to
//! Derjaguin's 2πCa e^{−κD}/κ for κa → ∞. Two spheres are integrated numerically
//! (composite Gauss–Legendre in r², on subintervals growing geometrically from the
//! contact zone, where the short-range integrand lives).

use std::f64::consts::PI;

use super::vdw::{HamakerForm, VanDerWaals};
use super::{PairGeometry, SurfaceForce};
use crate::error::{Check, Result};

/// A plate–plate interaction energy per unit area.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlateLaw {
    /// Van der Waals, E = −A/(12π h²), Hamaker constant A (J; positive attracts).
    VanDerWaals {
        /// Hamaker constant, J.
        hamaker: f64,
    },
    /// E = C e^{−κh}.
    Exponential {
        /// C, J/m² (the energy per area at h = 0).
        amplitude: f64,
        /// κ, 1/m.
        kappa: f64,
    },
}

impl PlateLaw {
    /// E(h), J/m².
    #[inline]
    pub fn energy(&self, h: f64) -> f64 {
        match *self {
            Self::VanDerWaals { hamaker } => -hamaker / (12.0 * PI * h * h),
            Self::Exponential { amplitude, kappa } => amplitude * (-kappa * h).exp(),
        }
    }

    /// Disjoining pressure Π(h) = −dE/dh, Pa (positive repels).
    #[inline]
    pub fn pressure(&self, h: f64) -> f64 {
        match *self {
            Self::VanDerWaals { hamaker } => -hamaker / (6.0 * PI * h * h * h),
            Self::Exponential { amplitude, kappa } => kappa * amplitude * (-kappa * h).exp(),
        }
    }

    /// The range over which the law acts near a gap `d` (m): the decay length, or the gap
    /// itself for the power law (its integrand falls off over a few gaps).
    fn scale(&self, d: f64) -> f64 {
        match *self {
            Self::VanDerWaals { .. } => d.max(1e-12),
            Self::Exponential { kappa, .. } => (1.0 / kappa).min(d.max(0.0) + 1.0 / kappa),
        }
    }
}

/// A pair interaction by surface element integration of a plate law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceElement {
    law: PlateLaw,
    geometry: PairGeometry,
}

/// Gauss–Legendre nodes and weights on [−1, 1], 8 points.
const GL8: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (-0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_65, 0.362_683_783_378_362),
    (0.183_434_642_495_65, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
];

/// First subinterval of r² as a fraction of the contact zone 2 R ℓ (R the Derjaguin
/// radius, ℓ the law's range), and the growth of the next ones: with 8 points each the
/// integrals agree with the closed sphere–plate forms to 1e-7 or better (tests; the last
/// subinterval holds the √(a² − r²) endpoint of the rim).
const FIRST: f64 = 1e-3;
const GROWTH: f64 = 2.0;

/// Subintervals of the rim part, in s = √(x_max − x).
const RIM_PIECES: usize = 8;

/// π ∫₀^{x_max} f(x) dx over x = r²: up to x_max/2 in subintervals growing from `first`
/// (the contact zone), beyond it in s = √(x_max − x) (dx = 2s ds), where the rim's
/// √(a² − r²) is smooth.
fn integrate_r2(x_max: f64, first: f64, f: impl Fn(f64) -> f64) -> f64 {
    let gl = |lo: f64, hi: f64, g: &dyn Fn(f64) -> f64| {
        let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
        half * GL8.iter().map(|&(t, w)| w * g(mid + half * t)).sum::<f64>()
    };
    let split = 0.5 * x_max;
    let mut sum = 0.0;
    let (mut lo, mut width) = (0.0, first.min(split));
    while lo < split {
        let hi = (lo + width).min(split);
        sum += gl(lo, hi, &f);
        lo = hi;
        width *= GROWTH;
    }
    let s_max = (x_max - split).sqrt();
    let rim = |s: f64| 2.0 * s * f(x_max - s * s);
    for k in 0..RIM_PIECES {
        let (a, b) = (k as f64, (k + 1) as f64);
        sum += gl(
            a * s_max / RIM_PIECES as f64,
            b * s_max / RIM_PIECES as f64,
            &rim,
        );
    }
    PI * sum
}

impl SurfaceElement {
    /// The SEI form of `law` for `geometry`.
    pub fn new(law: PlateLaw, geometry: PairGeometry) -> Result<Self> {
        match law {
            PlateLaw::VanDerWaals { hamaker } => {
                Check::new("Hamaker constant", "J", hamaker).finite()?;
            }
            PlateLaw::Exponential { amplitude, kappa } => {
                Check::new("plate energy at contact", "J/m^2", amplitude).finite()?;
                Check::new("inverse decay length", "1/m", kappa).positive()?;
            }
        }
        Ok(Self { law, geometry })
    }

    /// The two-sphere integral of `e` (energy or pressure per area) at separation `d`.
    fn spheres(&self, a1: f64, a2: f64, d: f64, e: impl Fn(f64) -> f64) -> f64 {
        let am = a1.min(a2);
        let g = d + a1 + a2;
        let r_eff = a1 * a2 / (a1 + a2);
        let first = FIRST * 2.0 * r_eff * self.law.scale(d);
        integrate_r2(am * am, first, |x| {
            let (s1, s2) = ((a1 * a1 - x).max(0.0).sqrt(), (a2 * a2 - x).max(0.0).sqrt());
            // the near caps' gap without cancellation: a − s = x/(a + s)
            let near = d + x / (a1 + s1) + x / (a2 + s2);
            e(near) - e(g - s1 + s2) - e(g + s1 - s2) + e(g + s1 + s2)
        })
    }

    /// The sphere–plate integral of `e` by quadrature (the closed forms' check).
    #[cfg(test)]
    fn plate_quadrature(&self, a: f64, d: f64, e: impl Fn(f64) -> f64) -> f64 {
        let first = FIRST * 2.0 * a * self.law.scale(d);
        integrate_r2(a * a, first, |x| {
            let s = (a * a - x).max(0.0).sqrt();
            e(d + x / (a + s)) - e(d + a + s)
        })
    }

    /// The closed sphere–plate energy of an exponential law (module docs).
    fn plate_exponential(amplitude: f64, kappa: f64, a: f64, d: f64) -> f64 {
        let k2 = 1.0 / (kappa * kappa);
        2.0 * PI
            * amplitude
            * ((-kappa * d).exp() * (a / kappa - k2)
                + (-kappa * (d + 2.0 * a)).exp() * (a / kappa + k2))
    }
}

impl SurfaceForce for SurfaceElement {
    fn energy(&self, d: f64) -> f64 {
        match (self.law, self.geometry) {
            (PlateLaw::VanDerWaals { hamaker }, g @ PairGeometry::SpherePlate { .. }) => {
                VanDerWaals::new(hamaker, g, HamakerForm::Full).map_or(f64::NAN, |v| v.energy(d))
            }
            (PlateLaw::Exponential { amplitude, kappa }, PairGeometry::SpherePlate { a }) => {
                Self::plate_exponential(amplitude, kappa, a, d)
            }
            (law, PairGeometry::SphereSphere { a1, a2 }) => {
                self.spheres(a1, a2, d, |h| law.energy(h))
            }
        }
    }

    fn force(&self, d: f64) -> f64 {
        match (self.law, self.geometry) {
            (PlateLaw::VanDerWaals { hamaker }, g @ PairGeometry::SpherePlate { .. }) => {
                VanDerWaals::new(hamaker, g, HamakerForm::Full).map_or(f64::NAN, |v| v.force(d))
            }
            (PlateLaw::Exponential { amplitude, kappa }, PairGeometry::SpherePlate { a }) => {
                kappa * Self::plate_exponential(amplitude, kappa, a, d)
            }
            (law, PairGeometry::SphereSphere { a1, a2 }) => {
                self.spheres(a1, a2, d, |h| law.pressure(h))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: f64 = 2.1e-6;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    /// The closed sphere–plate forms equal the SEI integral done numerically: Hamaker's
    /// exact energy for van der Waals, the exponential form for κa from 0.3 to 300 (so
    /// the quadrature that the two-sphere law relies on is checked too). Seen failing
    /// with the far hemisphere's sign flipped in the closed form.
    #[test]
    fn sphere_plate_closed_forms_are_the_integrals() {
        let vdw = SurfaceElement::new(
            PlateLaw::VanDerWaals { hamaker: 1e-20 },
            PairGeometry::SpherePlate { a: A },
        )
        .unwrap();
        for d in [0.3e-9, 3e-9, 30e-9, 300e-9, 3e-6] {
            let q = vdw.plate_quadrature(A, d, |h| vdw.law.energy(h));
            assert!(
                rel(vdw.energy(d), q) < 1e-7,
                "vdW at {d:e}: {} vs {q}",
                vdw.energy(d)
            );
            let qf = vdw.plate_quadrature(A, d, |h| vdw.law.pressure(h));
            assert!(rel(vdw.force(d), qf) < 1e-7, "vdW force at {d:e}");
        }
        for ka in [0.3, 3.0, 30.0, 300.0] {
            let law = PlateLaw::Exponential {
                amplitude: 1e-3,
                kappa: ka / A,
            };
            let s = SurfaceElement::new(law, PairGeometry::SpherePlate { a: A }).unwrap();
            for kd in [0.0, 0.5, 3.0] {
                let d = kd * A / ka;
                let q = s.plate_quadrature(A, d, |h| law.energy(h));
                assert!(
                    rel(s.energy(d), q) < 1e-7,
                    "κa {ka}, κD {kd}: {} vs {q}",
                    s.energy(d)
                );
                let qf = s.plate_quadrature(A, d, |h| law.pressure(h));
                assert!(rel(s.force(d), qf) < 1e-7, "force κa {ka}, κD {kd}");
            }
        }
    }

    /// Against Derjaguin: an exponential law's SEI energy → 2πCa e^{−κD}/κ as κa grows
    /// (relative gap −1/(κa) + O(e^{−2κa}): 1e-3 at κa = 1000), and is 32 % below it at κa
    /// = 3; two spheres → 2πC R e^{−κD}/κ with R = a1a2/(a1+a2).
    #[test]
    fn derjaguin_is_the_large_radius_limit() {
        let derjaguin =
            |c: f64, kappa: f64, r: f64, d: f64| 2.0 * PI * c * r * (-kappa * d).exp() / kappa;
        for (ka, bound) in [(1000.0, 1.1e-3), (100.0, 1.1e-2)] {
            let kappa = ka / A;
            let law = PlateLaw::Exponential {
                amplitude: 1e-3,
                kappa,
            };
            let d = 1.0 / kappa;
            let plate = SurfaceElement::new(law, PairGeometry::SpherePlate { a: A }).unwrap();
            assert!(
                rel(plate.energy(d), derjaguin(1e-3, kappa, A, d)) < bound,
                "plate κa {ka}"
            );
            let (a1, a2) = (A, 2.0 * A);
            let pair = SurfaceElement::new(law, PairGeometry::SphereSphere { a1, a2 }).unwrap();
            let r = a1 * a2 / (a1 + a2);
            let e = pair.energy(d);
            assert!(
                rel(e, derjaguin(1e-3, kappa, r, d)) < 2.0 * bound,
                "spheres κa {ka}: {e}"
            );
        }
        let kappa = 3.0 / A;
        let law = PlateLaw::Exponential {
            amplitude: 1e-3,
            kappa,
        };
        let plate = SurfaceElement::new(law, PairGeometry::SpherePlate { a: A }).unwrap();
        let ratio = plate.energy(0.0) / derjaguin(1e-3, kappa, A, 0.0);
        assert!((ratio - (1.0 - 1.0 / 3.0)).abs() < 1e-2, "κa = 3: {ratio}");
    }

    /// Two spheres: symmetric in the radii, tending to the sphere–plate law as one radius
    /// grows (a2 = 1000 a1: within 0.2 %), and the force is −dU/dD (central difference).
    #[test]
    fn two_spheres_symmetric_plate_limit_and_force() {
        let law = PlateLaw::Exponential {
            amplitude: 1e-3,
            kappa: 1.0 / 10e-9,
        };
        let d = 5e-9;
        let ab =
            SurfaceElement::new(law, PairGeometry::SphereSphere { a1: A, a2: 3.0 * A }).unwrap();
        let ba =
            SurfaceElement::new(law, PairGeometry::SphereSphere { a1: 3.0 * A, a2: A }).unwrap();
        assert!(rel(ab.energy(d), ba.energy(d)) < 1e-12);
        let big = SurfaceElement::new(
            law,
            PairGeometry::SphereSphere {
                a1: A,
                a2: 1000.0 * A,
            },
        )
        .unwrap();
        let plate = SurfaceElement::new(law, PairGeometry::SpherePlate { a: A }).unwrap();
        assert!(rel(big.energy(d), plate.energy(d)) < 2e-3);
        for l in [law, PlateLaw::VanDerWaals { hamaker: 1e-20 }] {
            let s = SurfaceElement::new(l, PairGeometry::SphereSphere { a1: A, a2: A }).unwrap();
            let h = 1e-3 * d;
            let fd = -(s.energy(d + h) - s.energy(d - h)) / (2.0 * h);
            assert!(rel(s.force(d), fd) < 1e-5, "{l:?}: {} vs {fd}", s.force(d));
        }
        // van der Waals of two equal spheres near contact → −A R/(6D), R = a/2
        let vdw = SurfaceElement::new(
            PlateLaw::VanDerWaals { hamaker: 1e-20 },
            PairGeometry::SphereSphere { a1: A, a2: A },
        )
        .unwrap();
        let near = 0.4e-9;
        assert!(rel(vdw.energy(near), -1e-20 * 0.5 * A / (6.0 * near)) < 1e-3);
    }
}
