//! Fluid–particle drag laws (SPEC §5) and the pressure-gradient force.
//!
//! Conventions (the "model A" / set II split of unresolved CFD-DEM, which the SPEC §5
//! momentum equation with its −ε∇p term uses):
//! - `u_f` is the interstitial (intrinsic, cell-averaged) fluid velocity at the particle,
//!   u_p the particle's; w = |u_f − u_p| is the slip speed; the superficial slip is ε w.
//! - The drag F excludes the pressure-gradient part, which acts separately as
//!   [`pressure_gradient_force`] −V_p ∇p. The fluid receives −Σ F (deposited as the
//!   exchange term R_pf) but not the pressure-gradient reaction, which its −ε∇p term
//!   already holds. Then a fixed bed in a periodic box of volume V obeys
//!   −∇p = Σ F/(ε V), and Σ (F − V_p ∇p) = −∇p V.
//! - Every law is F = β_i (u_f − u_p) with a scalar β_i ≥ 0 (N s/m) that depends on the
//!   slip speed; [`DragLaw::coefficient`] returns β_i, finite at w = 0, for the
//!   semi-implicit exchange K_pf = Σ β_i / V_cell.
//! - β_i is written as the Stokes coefficient 3π η d times a dimensionless factor;
//!   Re = ρ_f d w/η is the particle Reynolds number on the interstitial slip.
//!
//! Sources: Schiller & Naumann, VDI Z. 77, 318 (1933); Ergun, Chem. Eng. Prog. 48, 89
//! (1952); Wen & Yu, Chem. Eng. Prog. Symp. Ser. 62, 100 (1966); Gidaspow, *Multiphase
//! Flow and Fluidization* (1994); Huilin & Gidaspow, Chem. Eng. Sci. 58, 3777 (2003);
//! Di Felice, Int. J. Multiphase Flow 20, 153 (1994); Beetstra, van der Hoef & Kuipers,
//! AIChE J. 53, 489 (2007).

use std::f64::consts::PI;
use std::fmt;
use std::str::FromStr;

use colloidem_core::Vec3;
use colloidem_core::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// A drag law.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DragLaw {
    /// Stokes, F = 3π η d (u_f − u_p), voidage ignored.
    Stokes,
    /// Single particle, Schiller & Naumann (1933): C_d = 24 (1 + 0.15 Re^0.687)/Re
    /// (**corrected**: the study drops the 0.15), 0.44 above Re = 1000; voidage ignored.
    SchillerNaumann,
    /// Gidaspow (1994): Ergun (1952) for ε ≤ 0.8, Wen & Yu (1966) with ε^−2.65 above, as
    /// printed in SPEC §5 (**corrected** ε factor). Jumps at ε = 0.8 (by −13 % at low Re).
    Gidaspow,
    /// Gidaspow blended smoothly across ε = 0.8 (Huilin & Gidaspow 2003, MFIX's
    /// `GIDASPOW_BLEND`): (1 − φ) Ergun + φ Wen–Yu, φ = arctan(262.5 (ε − 0.8))/π + ½.
    /// Continuous, but 0.6 % under Stokes at ε = 1 (φ(1) = 0.9939).
    GidaspowBlended,
    /// Di Felice (1994): single-particle drag at the superficial slip with Dallavalle's
    /// C_d = (0.63 + 4.8/√Re_s)², times ε^−χ, χ = 3.7 − 0.65 exp(−(1.5 − log₁₀ Re_s)²/2).
    /// 4 % under Stokes as Re → 0 (4.8²/24 = 0.96).
    DiFelice,
    /// Beetstra, van der Hoef & Kuipers (2007), lattice-Boltzmann fit for random arrays
    /// of spheres: dense low-Re beds (Carman–Kozeny 10φ/ε² as φ grows).
    Beetstra,
}

impl DragLaw {
    /// Every law.
    pub const ALL: [DragLaw; 6] = [
        DragLaw::Stokes,
        DragLaw::SchillerNaumann,
        DragLaw::Gidaspow,
        DragLaw::GidaspowBlended,
        DragLaw::DiFelice,
        DragLaw::Beetstra,
    ];

    /// Name, as in the configuration: "stokes", "schiller_naumann", "gidaspow",
    /// "gidaspow_blended", "di_felice", "beetstra".
    pub fn name(&self) -> &'static str {
        match self {
            DragLaw::Stokes => "stokes",
            DragLaw::SchillerNaumann => "schiller_naumann",
            DragLaw::Gidaspow => "gidaspow",
            DragLaw::GidaspowBlended => "gidaspow_blended",
            DragLaw::DiFelice => "di_felice",
            DragLaw::Beetstra => "beetstra",
        }
    }

    /// Momentum-exchange coefficient β_i = |F|/w (N s/m) of one particle of diameter `d`
    /// (m, hydrodynamic) in a cell of voidage `eps` (0 < ε ≤ 1) at slip speed `slip` w
    /// (m/s, ≥ 0) in a fluid of density `rho_f` (kg/m³) and viscosity `eta` (Pa s).
    /// The arguments are trusted (checked once by the caller's configuration); at w = 0 it
    /// is the law's linear (Re → 0) limit.
    pub fn coefficient(&self, d: f64, eps: f64, slip: f64, rho_f: f64, eta: f64) -> f64 {
        debug_assert!(eps > 0.0 && eps <= 1.0, "voidage {eps} outside (0, 1]");
        let stokes = 3.0 * PI * eta * d;
        let re = rho_f * d * slip / eta;
        stokes
            * match self {
                DragLaw::Stokes => 1.0,
                DragLaw::SchillerNaumann => schiller_naumann(re),
                DragLaw::Gidaspow if eps <= 0.8 => ergun(eps, re),
                DragLaw::Gidaspow => wen_yu(eps, re),
                DragLaw::GidaspowBlended => {
                    let phi = (262.5 * (eps - 0.8)).atan() / PI + 0.5;
                    (1.0 - phi) * ergun(eps, re) + phi * wen_yu(eps, re)
                }
                DragLaw::DiFelice => di_felice(eps, eps * re),
                DragLaw::Beetstra => eps * beetstra(1.0 - eps, eps * re),
            }
    }
}

/// C_d Re/24 of Schiller & Naumann: 1 + 0.15 Re^0.687 up to Re = 1000, 0.44 Re/24 above.
fn schiller_naumann(re: f64) -> f64 {
    if re <= 1000.0 {
        1.0 + 0.15 * re.powf(0.687)
    } else {
        0.44 * re / 24.0
    }
}

/// Ergun's β = 150 (1 − ε)² η/(ε d²) + 1.75 (1 − ε) ρ_f w/d as a per-particle factor:
/// β V_p/((1 − ε) 3π η d) = (25/3)(1 − ε)/ε + (1.75/18) Re.
fn ergun(eps: f64, re: f64) -> f64 {
    25.0 / 3.0 * (1.0 - eps) / eps + 1.75 / 18.0 * re
}

/// Wen & Yu's β = ¾ C_d ε (1 − ε) ρ_f w/d · ε^−2.65, C_d of Schiller & Naumann at
/// Re_ε = ε Re, as a per-particle factor: (C_d Re_ε/24) ε^−2.65.
fn wen_yu(eps: f64, re: f64) -> f64 {
    schiller_naumann(eps * re) * eps.powf(-2.65)
}

/// Di Felice's exponent χ(Re_s) = 3.7 − 0.65 exp(−(1.5 − log₁₀ Re_s)²/2): 3.7 in the
/// viscous and inertial limits, least (3.05) at Re_s = 10^1.5.
pub fn di_felice_exponent(re_s: f64) -> f64 {
    if re_s > 0.0 {
        let l = 1.5 - re_s.log10();
        3.7 - 0.65 * (-0.5 * l * l).exp()
    } else {
        3.7
    }
}

/// Di Felice's F = ½ C_d ρ_f (π d²/4) (ε w)² ε^−χ as a per-particle factor of 3π η d w:
/// (C_d Re_s/24) ε^{1−χ}, with C_d Re_s = (0.63 √Re_s + 4.8)² at Re_s = ε Re.
fn di_felice(eps: f64, re_s: f64) -> f64 {
    let c = 0.63 * re_s.sqrt() + 4.8;
    c * c / 24.0 * eps.powf(1.0 - di_felice_exponent(re_s))
}

/// Beetstra's dimensionless drag F(φ, Re_s) = F_d/(3π η d ε w), φ = 1 − ε, Re_s = ε Re
/// (Beetstra, van der Hoef & Kuipers 2007, AIChE J. 53, 489, eq. 12):
/// F = 10φ/ε² + ε²(1 + 1.5√φ) + 0.413 Re_s/(24 ε²) ·
/// (1/ε + 3εφ + 8.4 Re_s^−0.343)/(1 + 10^{3φ} Re_s^{−(1+4φ)/2}).
/// Its first two terms are the low-Re form of van der Hoef, Beetstra & Kuipers (2005,
/// J. Fluid Mech. 528, 233).
pub fn beetstra(phi: f64, re_s: f64) -> f64 {
    let eps = 1.0 - phi;
    let low_re = 10.0 * phi / (eps * eps) + eps * eps * (1.0 + 1.5 * phi.sqrt());
    if re_s <= 0.0 {
        return low_re;
    }
    let inertial = 0.413 * re_s / (24.0 * eps * eps)
        * (1.0 / eps + 3.0 * eps * phi + 8.4 * re_s.powf(-0.343))
        / (1.0 + 10f64.powf(3.0 * phi) * re_s.powf(-0.5 * (1.0 + 4.0 * phi)));
    low_re + inertial
}

impl fmt::Display for DragLaw {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for DragLaw {
    type Err = Error;

    /// Parses a name ([`DragLaw::name`]); an unknown name is an error listing the valid
    /// ones.
    fn from_str(s: &str) -> Result<Self> {
        DragLaw::ALL
            .into_iter()
            .find(|l| l.name() == s)
            .ok_or_else(|| Error::Invalid {
                parameter: "drag law".into(),
                reason: format!(
                    "unknown name {s:?}: valid names are {}",
                    DragLaw::ALL.map(|l| l.name()).join(", ")
                ),
            })
    }
}

/// Drag force (N) on one particle of diameter `d` (m, hydrodynamic) in a cell of voidage
/// `eps` (0 < ε ≤ 1) with interstitial fluid velocity `u_f` and particle velocity `u_p`
/// (m/s), fluid density `rho_f` (kg/m³) and viscosity `eta` (Pa s); and the exchange
/// coefficient β_i = |F|/|u_f − u_p| (N s/m) for the semi-implicit treatment (finite
/// at zero slip). See the module docs for the conventions.
pub fn drag(
    law: DragLaw,
    d: f64,
    eps: f64,
    u_f: &Vec3,
    u_p: &Vec3,
    rho_f: f64,
    eta: f64,
) -> (Vec3, f64) {
    let slip = u_f - u_p;
    let beta = law.coefficient(d, eps, slip.norm(), rho_f, eta);
    (beta * slip, beta)
}

/// Pressure-gradient (generalised buoyancy) force −V_p ∇p (N) on a particle of volume
/// `volume` (m³) in a pressure gradient `grad_p` (Pa/m) interpolated to its centre
/// (SPEC §5). If the solver's p holds the hydrostatic part, this force includes
/// Archimedes' buoyancy; if p is the pressure without it, the particles' body force must
/// use the buoyant weight (ρ_p − ρ_f) V_p g instead of m g.
pub fn pressure_gradient_force(volume: f64, grad_p: &Vec3) -> Vec3 {
    -volume * grad_p
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Grid;
    use crate::interpolate::trilinear;
    use crate::smoothing::smooth;
    use crate::voidage::tests::Rng;
    use crate::voidage::{VoidageMethod, solid_volume, sphere_volume, voidage_from_solid};

    // a 5 µm particle in water: Re = ρ d w/η = 5 w (w in m/s)
    const D: f64 = 5e-6;
    const ETA: f64 = 1e-3;
    const RHO: f64 = 1000.0;

    fn slip_for(re: f64) -> f64 {
        re * ETA / (RHO * D)
    }

    fn force(law: DragLaw, eps: f64, re: f64) -> f64 {
        let (f, beta) = drag(
            law,
            D,
            eps,
            &Vec3::new(slip_for(re), 0.0, 0.0),
            &Vec3::zeros(),
            RHO,
            ETA,
        );
        assert!((f.norm() - beta * slip_for(re)).abs() <= 1e-15 * f.norm());
        f.x
    }

    #[test]
    fn hand_values() {
        // |F| (N) from the laws' printed forms, evaluated independently (F = ½ C_d ρ A w²,
        // F = β V_p w/(1 − ε), F = 3π η d ε w F_Beetstra), at (ε, Re = ρ d w/η)
        let table: [(DragLaw, f64, f64, f64); 16] = [
            (DragLaw::SchillerNaumann, 1.0, 0.1, 9.715422646451e-10),
            (DragLaw::SchillerNaumann, 1.0, 10.0, 1.630119782901e-07),
            (DragLaw::SchillerNaumann, 1.0, 2000.0, 6.911503837898e-04),
            (DragLaw::Gidaspow, 0.4, 1.0, 1.187260223669e-07),
            (DragLaw::Gidaspow, 0.6, 10.0, 6.152285613280e-07),
            (DragLaw::Gidaspow, 0.9, 1.0, 1.419883799961e-08),
            (DragLaw::Gidaspow, 0.9, 100.0, 5.359272684540e-06),
            (DragLaw::GidaspowBlended, 0.8, 1.0, 1.988342346886e-08),
            (DragLaw::GidaspowBlended, 0.5, 1.0, 7.939634312411e-08),
            (DragLaw::GidaspowBlended, 0.95, 10.0, 1.836060494676e-07),
            (DragLaw::DiFelice, 0.5, 1.0, 6.423325051374e-08),
            (
                DragLaw::DiFelice,
                0.9,
                31.622776601683793,
                1.026538144910e-06,
            ),
            (DragLaw::DiFelice, 0.7, 100.0, 8.386311150785e-06),
            (DragLaw::Beetstra, 0.5, 1.0, 9.669947502704e-08),
            (DragLaw::Beetstra, 0.6, 10.0, 7.121839078057e-07),
            (DragLaw::Beetstra, 0.9, 50.0, 2.332143567089e-06),
        ];
        for (law, eps, re, want) in table {
            let got = force(law, eps, re);
            assert!(
                (got / want - 1.0).abs() < 1e-10,
                "{law} at ε = {eps}, Re = {re}: {got:e} vs {want:e}"
            );
        }
        let stokes = 3.0 * PI * ETA * D * slip_for(7.0);
        assert!((force(DragLaw::Stokes, 0.5, 7.0) / stokes - 1.0).abs() < 1e-15);
    }

    #[test]
    fn every_law_reduces_to_stokes_as_the_bed_empties_and_re_vanishes() {
        // tolerance per law at ε = 1, Re = 1e-8 (and the coefficient at zero slip)
        let cases = [
            (DragLaw::Stokes, 0.0, 1e-15),
            (DragLaw::SchillerNaumann, 0.0, 1e-6), // 0.15 Re^0.687
            (DragLaw::Gidaspow, 0.0, 1e-6),        // Wen–Yu at ε = 1
            (DragLaw::GidaspowBlended, -0.00606, 1e-4), // φ(1) = 0.99394
            (DragLaw::DiFelice, -0.04, 1e-4),      // Dallavalle 4.8²/24 = 0.96, + 0.26 √Re
            (DragLaw::Beetstra, 0.0, 1e-4),        // 1.5 √(1 − ε) + O(Re^1.16)
        ];
        let stokes = 3.0 * PI * ETA * D;
        for (law, offset, tol) in cases {
            for eps in [1.0, 1.0 - 1e-9] {
                let w = slip_for(1e-8);
                let (f, beta) = drag(
                    law,
                    D,
                    eps,
                    &Vec3::new(0.0, w, -w),
                    &Vec3::new(0.0, 2.0 * w, 0.0),
                    RHO,
                    ETA,
                );
                let rel = beta / stokes - 1.0;
                eprintln!("{law}: Stokes-limit error {rel:+.2e}");
                assert!((rel - offset).abs() < tol, "{law}: {rel}");
                assert!((f - beta * Vec3::new(0.0, -w, -w)).norm() < 1e-15 * f.norm());
            }
            let at_rest = law.coefficient(D, 1.0, 0.0, RHO, ETA);
            assert!(
                at_rest.is_finite() && (at_rest / stokes - 1.0 - offset).abs() < tol,
                "{law}"
            );
        }
    }

    #[test]
    fn gidaspow_jumps_at_eps_0_8_and_the_blend_does_not() {
        let below = DragLaw::Gidaspow.coefficient(D, 0.8, 0.0, RHO, ETA);
        let above = DragLaw::Gidaspow.coefficient(D, 0.8 + 1e-12, 0.0, RHO, ETA);
        // Re → 0: Ergun (25/3)(0.2/0.8) = 2.083 vs Wen–Yu 0.8^−2.65 = 1.806, −13.3 %
        let jump = above / below - 1.0;
        eprintln!("Gidaspow at ε = 0.8, Re → 0: jump {jump:+.4}");
        assert!((jump - (0.8f64.powf(-2.65) / (25.0 / 12.0) - 1.0)).abs() < 1e-9);
        assert!((jump + 0.1329).abs() < 1e-3);
        for re in [0.0, 1.0, 100.0] {
            let w = slip_for(re);
            let b = |eps: f64| DragLaw::GidaspowBlended.coefficient(D, eps, w, RHO, ETA);
            assert!((b(0.8 + 1e-9) / b(0.8 - 1e-9) - 1.0).abs() < 1e-6);
            // half-way between the two branches at ε = 0.8
            let mid = 0.5
                * (DragLaw::Gidaspow.coefficient(D, 0.8, w, RHO, ETA)
                    + DragLaw::Gidaspow.coefficient(D, 0.8 + 1e-15, w, RHO, ETA));
            assert!((b(0.8) / mid - 1.0).abs() < 1e-9);
        }
    }

    /// Ergun's pressure gradient −dp/dx at superficial velocity `u` (Pa/m).
    fn ergun_gradient(eps: f64, u: f64) -> f64 {
        150.0 * (1.0 - eps).powi(2) * ETA * u / (eps.powi(3) * D * D)
            + 1.75 * (1.0 - eps) * RHO * u * u / (eps.powi(3) * D)
    }

    #[test]
    fn a_uniform_bed_recovers_ergun_and_balances_its_pressure_drop() {
        let v_p = sphere_volume(0.5 * D);
        for eps in [0.4, 0.6] {
            for u in [1e-4, 0.05, 2.0] {
                // per unit bed volume: (1 − ε)/V_p particles at interstitial slip u/ε
                let (f, _) = drag(
                    DragLaw::Gidaspow,
                    D,
                    eps,
                    &Vec3::new(u / eps, 0.0, 0.0),
                    &Vec3::zeros(),
                    RHO,
                    ETA,
                );
                let per_volume = (1.0 - eps) / v_p * f.x;
                let grad = per_volume / eps; // −∇p ε = Σ F/V
                assert!((grad / ergun_gradient(eps, u) - 1.0).abs() < 1e-12);
                // drag plus the pressure-gradient force carries the whole pressure drop
                let fp = pressure_gradient_force(v_p, &Vec3::new(-grad, 0.0, 0.0));
                assert!(((1.0 - eps) / v_p * (f.x + fp.x) / grad - 1.0).abs() < 1e-12);
            }
        }
        assert_eq!(
            pressure_gradient_force(2.0, &Vec3::new(1.0, -3.0, 0.5)),
            Vec3::new(-2.0, 6.0, -1.0)
        );
    }

    /// A fixed packing of solid fraction `phi` in a periodic box of `m`³ FCC unit cells,
    /// with grid cells of about one diameter (as in the study): the FCC lattice jittered
    /// (`sweeps` = 0), or randomised by `sweeps` hard-sphere Monte Carlo sweeps (no
    /// overlaps).
    fn packing(phi: f64, m: usize, sweeps: usize, seed: u64) -> (Grid, Vec<Vec3>) {
        let a = (4.0 * sphere_volume(0.5 * D) / phi).cbrt();
        let l = m as f64 * a;
        let n_cells = (l / D).round() as usize;
        let g = Grid::new(Vec3::zeros(), Vec3::new(l, l, l), [n_cells; 3], [true; 3]).unwrap();
        let mut rng = Rng(seed);
        let gap = a / 2f64.sqrt() - D;
        let shake = |rng: &mut Rng, size: f64| {
            Vec3::new(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5) * size
        };
        let mut x = Vec::new();
        for i in 0..m {
            for j in 0..m {
                for k in 0..m {
                    for b in [
                        [0.0, 0.0, 0.0],
                        [0.5, 0.5, 0.0],
                        [0.5, 0.0, 0.5],
                        [0.0, 0.5, 0.5],
                    ] {
                        let site = Vec3::new(i as f64 + b[0], j as f64 + b[1], k as f64 + b[2]) * a;
                        x.push(site + shake(&mut rng, gap / 3f64.sqrt()));
                    }
                }
            }
        }
        let overlaps = |x: &[Vec3], i: usize, p: &Vec3| {
            x.iter().enumerate().any(|(j, q)| {
                let mut d = p - q;
                d.iter_mut().for_each(|c| *c -= l * (*c / l).round());
                j != i && d.norm_squared() < D * D
            })
        };
        for _ in 0..sweeps {
            for i in 0..x.len() {
                let mut p = x[i] + shake(&mut rng, 1.5 * gap);
                p.iter_mut().for_each(|c| *c = c.rem_euclid(l));
                if !overlaps(&x, i, &p) {
                    x[i] = p;
                }
            }
        }
        (g, x)
    }

    #[test]
    fn packed_beds_give_the_ergun_and_carman_kozeny_pressure_gradient() {
        // voidage (divided, smoothed over λ = d, floored) → ε at each centre → drag at a
        // uniform superficial velocity U (interstitial U/ε) → −∇p = Σ F/Σ ε V_cell
        let u = 1e-3; // Re ≈ 0.005
        for phi in [0.4, 0.6] {
            for sweeps in [0, 200] {
                let (g, x) = packing(phi, 4, sweeps, 21);
                let r = vec![0.5 * D; x.len()];
                let mut solid = vec![0.0; g.len()];
                solid_volume(
                    &g,
                    VoidageMethod::Divided { markers: 40 },
                    &x,
                    &r,
                    &mut solid,
                )
                .unwrap();
                smooth(&g, &mut solid, D, &[]).unwrap();
                let mut eps = vec![0.0; g.len()];
                let dropped = voidage_from_solid(&g, &solid, 0.1, &mut eps).unwrap();
                assert_eq!(dropped, 0.0);
                let fluid: f64 = eps.iter().sum::<f64>() * g.cell_volume();
                let mean_eps = fluid / (g.len() as f64 * g.cell_volume());
                let solid_fraction =
                    x.len() as f64 * sphere_volume(0.5 * D) / (g.len() as f64 * g.cell_volume());
                assert!((1.0 - mean_eps - solid_fraction).abs() < 1e-12);
                let gradient = |law: DragLaw| {
                    x.iter()
                        .map(|xi| {
                            let e = trilinear(&g, &eps, xi);
                            drag(
                                law,
                                D,
                                e,
                                &Vec3::new(u / e, 0.0, 0.0),
                                &Vec3::zeros(),
                                RHO,
                                ETA,
                            )
                            .0
                            .x
                        })
                        .sum::<f64>()
                        / fluid
                };
                let e = 1.0 - solid_fraction;
                let ergun = ergun_gradient(e, u);
                let carman_kozeny = 180.0 * ETA * u * solid_fraction.powi(2) / (e.powi(3) * D * D);
                let gidaspow = gradient(DragLaw::Gidaspow) / ergun - 1.0;
                let beetstra = gradient(DragLaw::Beetstra) / carman_kozeny - 1.0;
                eprintln!(
                    "φ = {phi}, {}: Gidaspow/Ergun {gidaspow:+.3}, Beetstra/Carman–Kozeny {beetstra:+.3}",
                    if sweeps > 0 {
                        "hard-sphere Monte Carlo"
                    } else {
                        "jittered FCC"
                    }
                );
                assert!(gidaspow.abs() < 0.15 && beetstra.abs() < 0.15);
            }
        }
    }

    #[test]
    fn di_felice_exponent_limits_and_minimum() {
        assert!((di_felice_exponent(10f64.powf(1.5)) - 3.05).abs() < 1e-12);
        assert!((di_felice_exponent(1.0) - (3.7 - 0.65 * (-1.125f64).exp())).abs() < 1e-12);
        assert!((di_felice_exponent(100.0) - (3.7 - 0.65 * (-0.125f64).exp())).abs() < 1e-12);
        for re in [0.0, 1e-8, 1e8] {
            assert!((di_felice_exponent(re) - 3.7).abs() < 1e-6, "{re}");
        }
        // the law at ε = 0.5, Re_s = 1: C_d Re_s/24 = 5.43²/24, ε^{1−χ}
        let chi = di_felice_exponent(1.0);
        let want = 5.43f64.powi(2) / 24.0 * 0.5f64.powf(1.0 - chi);
        let got =
            DragLaw::DiFelice.coefficient(D, 0.5, slip_for(2.0), RHO, ETA) / (3.0 * PI * ETA * D);
        assert!((got / want - 1.0).abs() < 1e-12);
    }

    /// Hill, Koch & Ladd (2001) low-Re fit for random arrays, in Beetstra's normalisation
    /// (drag on the superficial velocity: ε times theirs).
    fn koch_hill(phi: f64) -> f64 {
        let total = if phi < 0.4 {
            (1.0 + 3.0 * (phi / 2.0).sqrt() + 135.0 / 64.0 * phi * phi.ln() + 16.14 * phi)
                / (1.0 + 0.681 * phi - 8.48 * phi * phi + 8.16 * phi.powi(3))
        } else {
            10.0 * phi / (1.0 - phi).powi(3)
        };
        (1.0 - phi) * total
    }

    #[test]
    fn beetstra_low_re_form_against_published_values() {
        // F(φ, 0) = 10φ/ε² + ε²(1 + 1.5√φ), evaluated by hand
        for (phi, want) in [
            (0.1, 2.428_784_636_9),
            (0.3, 7.015_025_059_4),
            (0.5, 20.515_165_042_9),
        ] {
            assert!(
                (beetstra(phi, 0.0) / want - 1.0).abs() < 1e-10,
                "{phi}: {}",
                beetstra(phi, 0.0)
            );
        }
        for phi in [0.1, 0.2, 0.3, 0.4, 0.5, 0.6] {
            let f = beetstra(phi, 0.0);
            let kh = f / koch_hill(phi) - 1.0;
            let ck = f / (10.0 * phi / (1.0 - phi).powi(2)) - 1.0;
            eprintln!(
                "φ = {phi}: Beetstra F = {f:.3}, vs Hill–Koch–Ladd {kh:+.3}, vs Carman–Kozeny {ck:+.3}"
            );
            assert!(kh.abs() < 0.07);
            if phi >= 0.4 {
                assert!(ck > 0.0 && ck < 0.07);
            }
        }
        // dilute: 1 + 1.5√φ + O(φ) — Stokes at φ = 0
        assert_eq!(beetstra(0.0, 0.0), 1.0);
        // inertia raises the drag, ∝ Re at large Re
        assert!(
            beetstra(0.3, 10.0) > beetstra(0.3, 1.0) && beetstra(0.3, 1.0) > beetstra(0.3, 0.0)
        );
    }

    #[test]
    fn names_parse_and_serialise() {
        for law in DragLaw::ALL {
            assert_eq!(law.name().parse::<DragLaw>().unwrap(), law);
            assert_eq!(
                serde_json::to_string(&law).unwrap(),
                format!("\"{}\"", law.name())
            );
        }
        let msg = "ergun".parse::<DragLaw>().unwrap_err().to_string();
        assert!(
            msg.contains("\"ergun\"") && msg.contains("stokes, schiller_naumann, gidaspow"),
            "{msg}"
        );
        assert!(msg.contains("di_felice, beetstra"), "{msg}");
    }
}
