//! Nothing in the solver is specific to the x axis or to the flow direction: the plane
//! Poiseuille inlet/outlet case and the Darcy membrane give the same numbers along every
//! axis and in reverse.

mod common;

use colloidem_core::Vec3;
use colloidem_fluid::Grid;
use colloidem_fluid::solver::{Boundary, Face, FluidConfig, FluidSolver, PorousZone, Schedule};
use common::*;

/// Vector with the components of `v` (along flow, wall-normal, third) placed on the axes
/// `(flow, normal, third)`.
fn place(v: [f64; 3], axes: [usize; 3]) -> Vec3 {
    let mut out = Vec3::zeros();
    for (i, &a) in axes.iter().enumerate() {
        out[a] = v[i];
    }
    out
}

/// Inlet/outlet channel of 8 cells across along `axes[0]`, walls normal to `axes[1]`,
/// inflow from the upper face when `reverse`. Returns (−dp/dx along the flow, the outflow
/// velocity, the pressure drop).
fn channel(axes: [usize; 3], reverse: bool) -> (f64, f64, f64) {
    let n = 8;
    let dx = H / n as f64;
    let hi = place([10.0 * H, H, dx], axes);
    let mut cells = [0; 3];
    let mut periodic = [false; 3];
    cells[axes[0]] = 10 * n;
    cells[axes[1]] = n;
    cells[axes[2]] = 1;
    periodic[axes[2]] = true;
    let grid = Grid::new(Vec3::zeros(), hi, cells, periodic).unwrap();
    let (inlet, outlet) = (Face::new(axes[0], reverse), Face::new(axes[0], !reverse));
    let cfg = FluidConfig::new(grid.clone(), MU, RHO)
        .with_boundary(Boundary::VelocityInlet {
            face: inlet,
            velocity: Schedule::constant(UBAR),
        })
        .with_boundary(Boundary::PressureOutlet {
            face: outlet,
            pressure: 0.0,
        });
    let mut s = FluidSolver::new(cfg, &[]).unwrap();
    s.solve_steady(1e-11, 100).unwrap();
    // slope of p along the flow axis over 50 … 150 µm of the flow direction
    let a = axes[0];
    let (mut sx, mut sy, mut sxx, mut sxy, mut m) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for c in 0..grid.len() {
        let [i, j, k] = grid.ijk(c);
        let x = grid.centre(i, j, k)[a];
        let xf = if reverse { 10.0 * H - x } else { x };
        if (50e-6..=150e-6).contains(&xf) {
            let p = s.pressure()[c];
            sx += xf;
            sy += p;
            sxx += xf * xf;
            sxy += xf * p;
            m += 1.0;
        }
    }
    let slope = (m * sxy - sx * sy) / (m * sxx - sx * sx);
    (-slope, s.superficial_velocity(), s.pressure_drop())
}

#[test]
fn poiseuille_is_the_same_along_every_axis_and_in_reverse() {
    let (g0, u0, dp0) = channel([0, 1, 2], false);
    assert!(
        (g0 / poiseuille_gradient() - (1.0 / (1.0 + 0.5 / 64.0))).abs() < 1e-6,
        "{g0}"
    );
    for axes in [[0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]] {
        for reverse in [false, true] {
            let (g, u, dp) = channel(axes, reverse);
            eprintln!(
                "flow along {} (walls ⊥ {}), reverse {reverse}: −dp/dx {g:.9e}, u_s {u:.9e}, Δp {dp:.9e}",
                axes[0], axes[1]
            );
            assert!(
                (g / g0 - 1.0).abs() < 1e-8,
                "{axes:?} {reverse}: {g} vs {g0}"
            );
            assert!(
                (u / u0 - 1.0).abs() < 1e-8,
                "{axes:?} {reverse}: {u} vs {u0}"
            );
            assert!(
                (dp / dp0 - 1.0).abs() < 1e-8,
                "{axes:?} {reverse}: {dp} vs {dp0}"
            );
        }
    }
}

#[test]
fn darcy_membrane_along_every_axis() {
    let (r_m, dp) = (2.4e9, 1e4);
    for a in 0..3 {
        for reverse in [false, true] {
            let mut cells = [4; 3];
            cells[a] = 24;
            let mut periodic = [true; 3];
            periodic[a] = false;
            let mut hi = Vec3::new(10e-6, 10e-6, 10e-6);
            hi[a] = 60e-6;
            let grid = Grid::new(Vec3::zeros(), hi, cells, periodic).unwrap();
            let (mut lo, mut zhi) = (Vec3::new(-1.0, -1.0, -1.0), Vec3::new(1.0, 1.0, 1.0));
            lo[a] = 21e-6;
            zhi[a] = 36e-6;
            let cfg = FluidConfig::new(grid, MU, RHO)
                .with_boundary(Boundary::PressureInlet {
                    face: Face::new(a, reverse),
                    pressure: Schedule::constant(dp),
                })
                .with_boundary(Boundary::PressureOutlet {
                    face: Face::new(a, !reverse),
                    pressure: 0.0,
                })
                .with_porous(PorousZone {
                    lo,
                    hi: zhi,
                    resistance: r_m,
                });
            let mut s = FluidSolver::new(cfg, &[]).unwrap();
            s.solve_steady(1e-12, 50).unwrap();
            let us = s.superficial_velocity();
            assert!(
                (us / (dp / (MU * r_m)) - 1.0).abs() < 1e-6,
                "axis {a}, reverse {reverse}: {us}"
            );
        }
    }
}
