//! Shared cases and analytic solutions of the fluid solver's integration tests.
#![allow(dead_code)]

use colloidem_core::Vec3;
use colloidem_fluid::Grid;
use colloidem_fluid::solver::{Boundary, Face, FluidConfig, FluidSolver, Schedule, SolverSettings};

/// Gap of the OpenFOAM plane-Poiseuille case, m.
pub const H: f64 = 20e-6;
/// Water, Pa s.
pub const MU: f64 = 1e-3;
/// kg/m³.
pub const RHO: f64 = 1000.0;
/// Mean velocity of the OpenFOAM cases, m/s.
pub const UBAR: f64 = 4.5e-3;

/// −dp/dx = 12 μ ū / H² of plane Poiseuille flow, Pa/m.
pub fn poiseuille_gradient() -> f64 {
    12.0 * MU * UBAR / (H * H)
}

/// Settings with the linear (OpenFOAM-like) or second-order wall closure.
pub fn settings(second_order_walls: bool) -> SolverSettings {
    SolverSettings {
        second_order_walls,
        ..SolverSettings::default()
    }
}

/// Periodic plane channel, `n` cells across H (walls at y = 0, H), 4 cells along the
/// periodic x, one periodic cell in z, driven by the body force `g` (N/m³ = −dp/dx).
pub fn periodic_channel(n: usize, g: f64, settings: SolverSettings) -> FluidSolver {
    let dx = H / n as f64;
    let grid = Grid::new(
        Vec3::zeros(),
        Vec3::new(4.0 * dx, H, dx),
        [4, n, 1],
        [true, false, true],
    )
    .unwrap();
    let cfg = FluidConfig::new(grid, MU, RHO)
        .with_body_force(Vec3::new(g, 0.0, 0.0))
        .with_settings(settings);
    FluidSolver::new(cfg, &[]).unwrap()
}

/// The OpenFOAM inletOutlet case: length 10 H, plug inflow ū at x-, p = 0 at x+, walls
/// at y = 0, H, one periodic cell in z (OpenFOAM: `empty`).
pub fn inlet_outlet_channel(n: usize, settings: SolverSettings) -> FluidSolver {
    let dx = H / n as f64;
    let grid = Grid::new(
        Vec3::zeros(),
        Vec3::new(10.0 * H, H, dx),
        [10 * n, n, 1],
        [false, false, true],
    )
    .unwrap();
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
    FluidSolver::new(cfg, &[]).unwrap()
}

/// Least-squares slope dp/dx of the cell pressures with x_lo ≤ x ≤ x_hi (as OpenFOAM's
/// post-processing of the inletOutlet case does), Pa/m.
pub fn pressure_slope(s: &FluidSolver, x_lo: f64, x_hi: f64) -> f64 {
    let g = s.grid();
    let (mut sx, mut sy, mut sxx, mut sxy, mut m) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for c in 0..g.len() {
        let [i, j, k] = g.ijk(c);
        let x = g.centre(i, j, k).x;
        if x >= x_lo && x <= x_hi {
            let p = s.pressure()[c];
            sx += x;
            sy += p;
            sxx += x * x;
            sxy += x * p;
            m += 1.0;
        }
    }
    (m * sxy - sx * sy) / (m * sxx - sx * sx)
}

/// Flow rate of fully developed flow in a square duct of side `a` under the pressure
/// gradient `g` (Pa/m): the classical series (e.g. White, Viscous Fluid Flow, eq. 3-48)
/// Q = 4 b⁴ G/(3 μ) [1 − 192/π⁵ Σ_{n odd} tanh(nπ/2)/n⁵], b = a/2.
pub fn duct_flow_rate(a: f64, g: f64, mu: f64) -> f64 {
    let b = a / 2.0;
    let mut s = 0.0;
    let mut n = 1;
    while n < 401 {
        let nf = n as f64;
        s += (nf * std::f64::consts::PI / 2.0).tanh() / nf.powi(5);
        n += 2;
    }
    4.0 * b.powi(4) * g / (3.0 * mu) * (1.0 - 192.0 / std::f64::consts::PI.powi(5) * s)
}

/// Mean velocity of plane Poiseuille start-up from rest under the gradient g (series
/// solution of the diffusion equation): ū(t) = G H²/(12 μ) − Σ_{n odd} 8 G H²/(μ π⁴ n⁴)
/// exp(−n² π² ν t / H²).
pub fn startup_mean_velocity(g: f64, t: f64) -> f64 {
    let nu = MU / RHO;
    let mut u = g * H * H / (12.0 * MU);
    let mut n = 1;
    while n < 2001 {
        let nf = n as f64;
        let pi = std::f64::consts::PI;
        u -= 8.0 * g * H * H / (MU * pi.powi(4) * nf.powi(4))
            * (-nf * nf * pi * pi * nu * t / (H * H)).exp();
        n += 2;
    }
    u
}
