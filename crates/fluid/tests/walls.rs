//! Solid cells from the DEM walls (SPEC §5 "no-slip walls (solid cells from the same
//! geometry as the DEM walls)", §6 pillar arrays): plates made of wall objects, a
//! staggered pillar array, and the agreement of transient stepping with the steady solve.

mod common;

use colloidem_core::Vec3;
use colloidem_core::walls::{Wall, WallShape};
use colloidem_fluid::Grid;
use colloidem_fluid::solver::{Boundary, Face, FluidConfig, FluidSolver, Schedule, SolverSettings};
use common::*;

#[test]
fn plates_made_of_solid_cells_match_domain_walls() {
    // the periodic channel of the convergence test, but with the plates as solid boxes
    // (two rows of solid cells each side) in a domain periodic in y as well
    let n = 16;
    let dx = H / n as f64;
    let grid = Grid::new(
        Vec3::new(0.0, -2.0 * dx, 0.0),
        Vec3::new(4.0 * dx, H + 2.0 * dx, dx),
        [4, n + 4, 1],
        [true; 3],
    )
    .unwrap();
    let plate = |name: &str, lo: f64, hi: f64| {
        Wall::new(
            name,
            WallShape::SolidBox {
                lo: Vec3::new(-1.0, lo, -1.0),
                hi: Vec3::new(1.0, hi, 1.0),
            },
        )
        .unwrap()
    };
    let walls = [plate("bottom", -1.0, 0.0), plate("top", H, 1.0)];
    let g = poiseuille_gradient();
    let cfg = FluidConfig::new(grid, MU, RHO).with_body_force(Vec3::new(g, 0.0, 0.0));
    let mut s = FluidSolver::new(cfg, &walls).unwrap();
    assert_eq!(s.solid().iter().filter(|&&b| b).count(), 4 * 4);
    s.solve_steady(1e-13, 100).unwrap();
    // superficial velocity is over the whole cross-section, H + 4 dx
    let ubar = s.superficial_velocity() * (H + 4.0 * dx) / H;
    let mut reference = periodic_channel(n, g, SolverSettings::default());
    reference.solve_steady(1e-13, 100).unwrap();
    assert!(
        (ubar / reference.superficial_velocity() - 1.0).abs() < 1e-10,
        "{ubar}"
    );
    for (c, u) in s.cell_velocity().iter().enumerate() {
        if s.solid()[c] {
            assert_eq!(*u, Vec3::zeros());
        }
    }
}

/// SPEC §6.1 staggered square pillars (here 2-D, one cell deep): a channel of 8 pillar
/// columns, 5 µm pillars, 2.5 µm cells; plug inflow at 4.5 mm/s.
fn pillar_array(settings: SolverSettings) -> (FluidSolver, Vec<Wall>) {
    let h = 2.5e-6;
    let grid = Grid::new(
        Vec3::zeros(),
        Vec3::new(160e-6, 40e-6, h),
        [64, 16, 1],
        [false, false, true],
    )
    .unwrap();
    let mut walls = Vec::new();
    for col in 0..6 {
        let x = 30e-6 + 20e-6 * col as f64;
        let shift = if col % 2 == 0 { 0.0 } else { 10e-6 };
        for row in 0..2 {
            let y = 10e-6 + shift + 20e-6 * row as f64;
            if y > 40e-6 {
                continue;
            }
            walls.push(
                Wall::new(
                    format!("pillar {col}.{row}"),
                    WallShape::Pillar {
                        axis: 2,
                        centre: [x, y],
                        half_width: [2.5e-6, 2.5e-6],
                        from: -1.0,
                        to: 1.0,
                    },
                )
                .unwrap(),
            );
        }
    }
    let cfg = FluidConfig::new(grid, MU, RHO)
        .with_boundary(Boundary::VelocityInlet {
            face: Face::XMinus,
            velocity: Schedule::constant(UBAR),
        })
        .with_boundary(Boundary::PressureOutlet {
            face: Face::XPlus,
            pressure: 0.0,
        })
        .with_settings(settings);
    let s = FluidSolver::new(cfg, &walls).unwrap();
    (s, walls)
}

#[test]
fn pillar_array_transient_steps_reach_the_steady_solution() {
    let (mut steady, _) = pillar_array(SolverSettings::default());
    let r = steady.solve_steady(1e-11, 200).unwrap();
    eprintln!(
        "pillar array steady: Δp = {:.4} Pa ({r:?})",
        steady.pressure_drop()
    );
    assert!(steady.solid().iter().any(|&b| b));
    assert!((steady.superficial_velocity() / UBAR - 1.0).abs() < 1e-8);
    assert!(steady.pressure_drop() > 0.0);
    // transient from rest with a large step (implicit: stable at ν Δt/h² = 16)
    let (mut s, _) = pillar_array(SolverSettings {
        pressure_tolerance: 1e-12,
        ..Default::default()
    });
    let dt = 1e-4;
    let mut t = 0.0;
    for k in 0..200 {
        let r = s.step(dt, t).unwrap();
        assert!(r.relative_divergence < 1e-10, "{r:?}");
        t += dt;
        if k % 20 == 19 {
            eprintln!("step {}: Δp {:.9} Pa", k + 1, s.pressure_drop());
        }
    }
    let (a, b) = (s.pressure_drop(), steady.pressure_drop());
    eprintln!("transient Δp {a:.6} Pa, steady {b:.6} Pa");
    assert!((a / b - 1.0).abs() < 1e-6, "{a} vs {b}");
    let du = s
        .cell_velocity()
        .iter()
        .zip(steady.cell_velocity())
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max);
    assert!(du < 1e-6 * UBAR, "{du}");
}
