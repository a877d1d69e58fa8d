//! A fixed number of transient steps of a bare channel on one of the studies' thin grids
//! or on the 131k-cell icoFoam duct, for instruction counts of the fluid kernels:
//!
//! ```text
//! cargo build --release -p colloidem-fluid --example thin_grid
//! RAYON_NUM_THREADS=1 valgrind --tool=callgrind --separate-callers=1 \
//!     target/release/examples/thin_grid chip 10
//! ```
//!
//! Grids (cells 5 µm, velocity inlet 4.5 mm/s at x−, p = 0 at x+, no-slip on the other
//! bounded faces, the solver's default settings: tolerances 1e-10, two smoothing sweeps):
//! - `chip`: study 1's staggered chip, 112 × 20 × 10 cells, periodic across y (without
//!   its pillars);
//! - `pore`: study 2's pore grid, 60 × 14 × 10 cells, periodic across y (without the pore);
//! - `cake`: the soft-cake cell, 8 × 8 × 24 cells, periodic across x and y, flow along z
//!   (inlet z−, outlet z+);
//! - `cube`, `cube64`: the icoFoam duct of `tests/throughput.rs` at n = 32 (128 × 32 × 32
//!   cells of 0.625 µm) and n = 64 (256 × 64 × 64 cells of 0.3125 µm), four walls
//!   (pressure tolerance 1e-6, momentum 1e-7 as there).
//!
//! The fluid step is 2.8 µs (2 τ_p of the studies' 5 µm particles at their DEM step;
//! 1 µs for the cube, as in the throughput test). A third argument `coupled` sets new
//! particle fields before every step (voidage 0.9–1, exchange 1e5 kg m⁻³ s⁻¹, as the
//! coupled row of `tests/throughput.rs`), so the operators are rebuilt in every step as
//! in a CFD-DEM run. Prints the cells, the steps and the pressure and momentum
//! iterations, so that an instruction count divides into instructions per cell per
//! iteration.

use std::env;
use std::process::ExitCode;

use colloidem_core::Vec3;
use colloidem_fluid::Grid;
use colloidem_fluid::solver::{Boundary, Face, FluidConfig, FluidSolver, Schedule, SolverSettings};

/// The solver of grid `name`, and its fluid step (s).
fn build(name: &str) -> Option<(FluidSolver, f64)> {
    let h = 5e-6;
    let (cells, periodic, inlet, outlet, settings, h, dt) = match name {
        "chip" => (
            [112, 20, 10],
            [false, true, false],
            Face::XMinus,
            Face::XPlus,
            SolverSettings::default(),
            h,
            2.8e-6,
        ),
        "pore" => (
            [60, 14, 10],
            [false, true, false],
            Face::XMinus,
            Face::XPlus,
            SolverSettings::default(),
            h,
            2.8e-6,
        ),
        "cake" => (
            [8, 8, 24],
            [true, true, false],
            Face::ZMinus,
            Face::ZPlus,
            SolverSettings::default(),
            h,
            2.8e-6,
        ),
        "cube" | "cube64" => {
            let n = if name == "cube" { 32 } else { 64 };
            (
                [4 * n, n, n],
                [false; 3],
                Face::XMinus,
                Face::XPlus,
                SolverSettings {
                    pressure_tolerance: 1e-6,
                    momentum_tolerance: 1e-7,
                    ..Default::default()
                },
                20e-6 / n as f64,
                1e-6,
            )
        }
        _ => return None,
    };
    let hi = Vec3::new(
        cells[0] as f64 * h,
        cells[1] as f64 * h,
        cells[2] as f64 * h,
    );
    let grid = Grid::new(Vec3::zeros(), hi, cells, periodic).ok()?;
    let cfg = FluidConfig::new(grid, 1e-3, 1000.0)
        .with_boundary(Boundary::VelocityInlet {
            face: inlet,
            velocity: Schedule::constant(4.5e-3),
        })
        .with_boundary(Boundary::PressureOutlet {
            face: outlet,
            pressure: 0.0,
        })
        .with_settings(settings);
    Some((FluidSolver::new(cfg, &[]).ok()?, dt))
}

fn main() -> ExitCode {
    let args: Vec<String> = env::args().collect();
    let name = args.get(1).map_or("chip", String::as_str);
    let steps: usize = match args.get(2).map_or(Ok(10), |s| s.parse()) {
        Ok(n) => n,
        Err(e) => {
            eprintln!("steps: {e}");
            return ExitCode::FAILURE;
        }
    };
    let Some((mut solver, dt)) = build(name) else {
        eprintln!("usage: thin_grid chip|pore|cake|cube|cube64 [steps] [coupled]");
        return ExitCode::FAILURE;
    };
    let coupled = args.get(3).is_some_and(|a| a == "coupled");
    let cells = solver.grid().len();
    let (mut eps, k, up) = (
        vec![1.0; cells],
        vec![1e5; cells],
        vec![Vec3::zeros(); cells],
    );
    let (mut pit, mut uit) = (0, 0);
    for s in 0..steps {
        if coupled {
            for (c, e) in eps.iter_mut().enumerate() {
                *e = 1.0 - 0.1 * (((c + s) % 7) as f64 / 7.0);
            }
            if let Err(e) = solver.set_particle_fields(&eps, &k, &up) {
                eprintln!("step {s}: {e}");
                return ExitCode::FAILURE;
            }
        }
        match solver.step(dt, s as f64 * dt) {
            Ok(r) => {
                pit += r.pressure_iterations;
                uit += r.momentum_iterations;
            }
            Err(e) => {
                eprintln!("step {s}: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    println!(
        "{name}: {} cells, {steps} steps, {pit} pressure and {uit} momentum iterations, \
         pressure drop {:.6e} Pa",
        solver.grid().len(),
        solver.pressure_drop()
    );
    ExitCode::SUCCESS
}
