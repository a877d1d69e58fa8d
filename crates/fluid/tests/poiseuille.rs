//! Plane Poiseuille flow (SPEC §5 validation; the OpenFOAM anchor in
//! shared/peers/openfoam/README.md §1): pressure drop, second-order convergence,
//! comparison with simpleFoam, start-up transient and mass conservation.

mod common;

use colloidem_core::Vec3;
use colloidem_fluid::Grid;
use colloidem_fluid::solver::{Boundary, Face, FluidConfig, FluidSolver, Schedule, SolverSettings};
use common::*;

/// OpenFOAM v1912 simpleFoam, `results/poiseuille.csv` (both variants agree to all
/// digits): N cells across the gap and the numerical −dp/dx at ū = 4.5 mm/s, Pa/m,
/// against the analytic 1.35e5 Pa/m. Relative errors −1.111e−1, −3.030e−2, −7.752e−3,
/// −1.949e−3 (the closed form of the cell-centred scheme with the half-cell wall
/// gradient: −dp/dx_num = 12 μ ū/H² / (1 + 2/N²)).
const OPENFOAM: [(usize, f64); 4] = [
    (4, 1.200000e5),
    (8, 1.309091e5),
    (16, 1.339535e5),
    (32, 1.347368e5),
];

/// −dp/dx at the mean velocity ū of the periodic channel (the problem is linear: the
/// gradient that gives ū is g ū/u_s for the flow u_s under the gradient g).
fn periodic_gradient(n: usize, second_order: bool) -> f64 {
    let g = poiseuille_gradient();
    let mut s = periodic_channel(n, g, settings(second_order));
    let r = s.solve_steady(1e-13, 100).unwrap();
    assert!(r.relative_divergence < 1e-12, "{r:?}");
    g * UBAR / s.superficial_velocity()
}

#[test]
fn plane_poiseuille_converges_at_second_order_and_beats_openfoam() {
    let exact = poiseuille_gradient();
    let mut errors = Vec::new();
    for &(n, of) in &OPENFOAM {
        let ours = periodic_gradient(n, true);
        let linear = periodic_gradient(n, false);
        let (e, e_lin, e_of) = (ours / exact - 1.0, linear / exact - 1.0, of / exact - 1.0);
        eprintln!(
            "N = {n:2}: dp/dx error ours {e:+.4e}, linear closure {e_lin:+.4e}, OpenFOAM {e_of:+.4e}"
        );
        // The linear (noSlip-like) closure is OpenFOAM's scheme: same numbers to the 7
        // digits the CSV holds (tolerance 1e-6 relative = its rounding).
        assert!(
            (linear / of - 1.0).abs() < 1e-6,
            "N = {n}: linear closure {linear} vs OpenFOAM {of}"
        );
        // The second-order wall closure is exact at the nodes for a parabola, so the only
        // error is the midpoint quadrature of the flow rate: −dp/dx_num = exact/(1 + 1/(2N²)).
        let closed = 1.0 / (1.0 + 0.5 / (n * n) as f64) - 1.0;
        assert!(
            (e - closed).abs() < 1e-9,
            "N = {n}: {e} vs closed form {closed}"
        );
        // at least as good as OpenFOAM at every resolution: 3.7× (N = 4) to 4× smaller
        assert!(
            e.abs() <= 0.28 * e_of.abs(),
            "N = {n}: ours {e}, OpenFOAM {e_of}"
        );
        errors.push(e.abs());
    }
    // within 1 % at 16 cells across (the requirement; we get 0.195 %)
    assert!(errors[2] < 0.01, "{}", errors[2]);
    // second order: the error ratio per halving of the cell is 4 (± 3 %)
    for w in errors.windows(2) {
        let ratio = w[0] / w[1];
        eprintln!("error ratio {ratio:.4}");
        assert!((ratio - 4.0).abs() < 0.12, "ratio {ratio}");
    }
}

#[test]
fn inlet_outlet_channel_matches_the_analytic_gradient_and_openfoam() {
    let exact = poiseuille_gradient();
    for (n, of) in [(8usize, OPENFOAM[1].1), (16, OPENFOAM[2].1)] {
        for second in [true, false] {
            let mut s = inlet_outlet_channel(n, settings(second));
            let r = s.solve_steady(1e-11, 100).unwrap();
            // the outflow equals the plug inflow (mass conservation; the Schur-complement CG
            // stops at 1e-10 of the cells' throughflow, in the L2 norm over the cells)
            assert!(
                (s.superficial_velocity() / UBAR - 1.0).abs() < 1e-8,
                "{}",
                s.superficial_velocity()
            );
            assert!(r.relative_divergence < 1e-8, "{r:?}");
            // slope over the developed part 50 … 150 µm, as OpenFOAM's post-processing
            let grad = -pressure_slope(&s, 50e-6, 150e-6);
            let e = grad / exact - 1.0;
            eprintln!(
                "inlet/outlet N = {n}, second-order walls {second}: dp/dx error {e:+.4e} ({r:?})"
            );
            if second {
                let closed = 1.0 / (1.0 + 0.5 / (n * n) as f64) - 1.0;
                // developed flow: same as the periodic channel (entrance length ≈ 0.6 H = 12 µm
                // at Re = 0.09; convection makes the difference, 1e-6 relative)
                assert!((e - closed).abs() < 1e-6, "{e} vs {closed}");
                if n == 16 {
                    assert!(e.abs() < 0.01);
                }
            } else {
                assert!(
                    (grad / of - 1.0).abs() < 1e-6,
                    "linear closure {grad} vs OpenFOAM inletOutlet {of}"
                );
            }
            // velocity profile in the column nearest x = 150 µm: OpenFOAM's u_cell,max at
            // N = 16 is 6.697674e-3 m/s (linear closure); ours (second order) is the exact
            // parabola through the cell centres, scaled by 1/(1 + 1/(2N²)) so that its
            // midpoint-rule flow rate is ū H.
            let g = s.grid().clone();
            let i = ((150e-6 - g.lo.x) / (g.spacing().x)).floor() as usize;
            let j = n / 2;
            let u = s.cell_velocity()[g.index(i, j, 0)].x;
            let y = g.centre(i, j, 0).y;
            let analytic = 6.0 * UBAR * y * (H - y) / (H * H) / (1.0 + 0.5 / (n * n) as f64);
            if second {
                assert!(
                    (u / analytic - 1.0).abs() < 1e-6,
                    "u {u} vs analytic {analytic}"
                );
            } else if n == 16 {
                assert!(
                    (u / 6.697674e-3 - 1.0).abs() < 1e-6,
                    "u {u} vs OpenFOAM 6.697674e-3"
                );
            }
        }
    }
}

#[test]
fn startup_from_rest_follows_the_series_solution() {
    // periodic channel, 32 cells across, impulsively driven by the analytic gradient;
    // implicit Euler with Δt = 2e-4 H²/ν.
    let g = poiseuille_gradient();
    let nu = MU / RHO;
    let mut s = periodic_channel(
        32,
        g,
        SolverSettings {
            pressure_tolerance: 1e-12,
            ..Default::default()
        },
    );
    let dt = 2e-4 * H * H / nu;
    let mut t = 0.0;
    let mut worst: f64 = 0.0;
    for step in 1..=2500 {
        let r = s.step(dt, t).unwrap();
        t += dt;
        assert!(r.relative_divergence < 1e-12, "step {step}: {r:?}");
        if step % 250 == 0 {
            let ours = s.superficial_velocity();
            let series = startup_mean_velocity(g, t);
            let e = (ours - series) / UBAR;
            eprintln!(
                "t = {:.3} H²/ν: ū {ours:.6e}, series {series:.6e}, error {e:+.2e} of ū_steady",
                t * nu / (H * H)
            );
            worst = worst.max(e.abs());
        }
    }
    // Tolerance 0.5 % of the steady mean velocity: the space error of the mean is 0.05 %
    // at N = 32 (quadrature, see the convergence test) and the time error of implicit
    // Euler is ½ λ Δt ≈ 0.1 % of the decaying part for the slowest mode.
    assert!(worst < 5e-3, "worst {worst}");
    // after 0.5 H²/ν the flow is within e^{−π²/2} of steady; the steady solve agrees
    let mut steady = periodic_channel(32, g, SolverSettings::default());
    steady.solve_steady(1e-12, 100).unwrap();
    let (a, b) = (s.superficial_velocity(), steady.superficial_velocity());
    assert!(
        (a - startup_mean_velocity(g, t)).abs() < 1e-3 * b,
        "{a} {b}"
    );
}

#[test]
fn transient_steps_conserve_mass_with_moving_voidage_and_flow_reversal() {
    // inlet/outlet channel 16 cells across with a blob of particles (ε down to 0.6,
    // exchange coefficient) that moves downstream; the inlet velocity ramps up, holds,
    // and reverses (backwash) while the voidage changes every step.
    let n = 16;
    let dx = H / n as f64;
    let grid = Grid::new(
        Vec3::zeros(),
        Vec3::new(4.0 * H, H, 4.0 * dx),
        [4 * n, n, 4],
        [false, false, true],
    )
    .unwrap();
    let velocity =
        Schedule::new(vec![0.0, 2e-5, 6e-5, 8e-5], vec![0.0, UBAR, UBAR, -UBAR]).unwrap();
    let cfg = FluidConfig::new(grid.clone(), MU, RHO)
        .with_boundary(Boundary::VelocityInlet {
            face: Face::XMinus,
            velocity: velocity.clone(),
        })
        .with_boundary(Boundary::PressureOutlet {
            face: Face::XPlus,
            pressure: 0.0,
        })
        .with_settings(SolverSettings {
            pressure_tolerance: 1e-13,
            ..Default::default()
        });
    let mut s = FluidSolver::new(cfg, &[]).unwrap();
    let dt = 1e-6;
    let mut t = 0.0;
    let vol = grid.cell_volume();
    let area = H * 4.0 * dx;
    // voidage set before the first step has no history (no ∂ε/∂t in the first step)
    let mut eps_prev: Option<Vec<f64>> = None;
    for step in 0..100 {
        // blob centred at x_c(t), radius 8 µm
        let xc = 20e-6 + 0.5 * step as f64 * 1e-6;
        let mut eps = vec![1.0; grid.len()];
        let mut k = vec![0.0; grid.len()];
        let up = vec![Vec3::new(5e-4, 0.0, 0.0); grid.len()];
        for c in 0..grid.len() {
            let [i, j, kk] = grid.ijk(c);
            let x = grid.centre(i, j, kk);
            let r2 = (x.x - xc).powi(2) + (x.y - H / 2.0).powi(2);
            let f = (-r2 / (8e-6f64).powi(2)).exp();
            eps[c] = 1.0 - 0.4 * f;
            k[c] = 1e7 * f;
        }
        s.set_particle_fields(&eps, &k, &up).unwrap();
        let r = s.step(dt, t).unwrap();
        t += dt;
        // near round-off: the solver tolerance is 1e-13 of the throughflow
        assert!(r.relative_divergence < 1e-11, "step {step}: {r:?}");
        // global balance: outflow − inflow = −Σ V ∂ε/∂t
        let inflow = velocity.value(t) * area;
        let outflow = s.superficial_velocity() * area;
        let before = eps_prev.as_ref().unwrap_or(&eps);
        let deps: f64 = eps
            .iter()
            .zip(before)
            .map(|(a, b)| (a - b) * vol / dt)
            .sum();
        let scale = UBAR * area;
        assert!(
            ((outflow - inflow) + deps).abs() < 1e-10 * scale,
            "step {step}: {outflow} {inflow} {deps}"
        );
        eps_prev = Some(eps);
    }
    // after the reversal the flow leaves through the inlet face
    assert!(s.superficial_velocity() < 0.0);
}
