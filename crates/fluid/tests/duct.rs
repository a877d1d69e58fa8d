//! Fully developed flow in a square duct (SPEC §5 validation): flow rate under a given
//! pressure gradient against the series solution.

mod common;

use colloidem_core::Vec3;
use colloidem_fluid::Grid;
use colloidem_fluid::solver::{FluidConfig, FluidSolver, SolverSettings};
use common::*;

/// Flow rate (m³/s) of a periodic square duct of side H with n cells across, under the
/// gradient g (Pa/m), from the steady solver.
fn duct(n: usize, g: f64, second_order_walls: bool) -> f64 {
    let dx = H / n as f64;
    let grid = Grid::new(
        Vec3::zeros(),
        Vec3::new(2.0 * dx, H, H),
        [2, n, n],
        [true, false, false],
    )
    .unwrap();
    let cfg = FluidConfig::new(grid, MU, RHO)
        .with_body_force(Vec3::new(g, 0.0, 0.0))
        .with_settings(SolverSettings {
            second_order_walls,
            ..Default::default()
        });
    let mut s = FluidSolver::new(cfg, &[]).unwrap();
    let r = s.solve_steady(1e-13, 100).unwrap();
    assert!(r.relative_divergence < 1e-12, "{r:?}");
    s.superficial_velocity() * H * H
}

#[test]
fn square_duct_flow_rate_matches_the_series_solution() {
    let g = 1.35e5;
    let exact = duct_flow_rate(H, g, MU);
    let mut errors = Vec::new();
    for n in [4usize, 8, 16, 32] {
        let q = duct(n, g, true);
        let e = q / exact - 1.0;
        let e_lin = duct(n, g, false) / exact - 1.0;
        eprintln!("duct N = {n:2}: flow-rate error {e:+.4e} (linear wall closure {e_lin:+.4e})");
        errors.push(e.abs());
        if n == 16 {
            // the requirement: within 1 % at 16 cells across (we get 0.25 %). The linear
            // half-cell closure (OpenFOAM's noSlip) gives +1.50 % here: a uniform wall slip
            // of the cell-centred scheme that the second-order closure removes.
            assert!(e.abs() < 0.01, "{e}");
            assert!((e_lin - 1.4964e-2).abs() < 2e-5, "{e_lin}");
        }
    }
    // convergence at least second order (observed order 2.4–2.5: the O(h²) quadrature of
    // the flow rate and the O(h³) of the wall closure partly cancel)
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        eprintln!("observed order {order:.3}");
        assert!(order > 1.9 && order < 3.0, "{order}");
    }
}
