//! Throughput of one transient step on OpenFOAM's icoFoam duct case
//! (shared/peers/openfoam/throughput/box: 80 × 20 × 20 µm, cubic cells, n across and 4n
//! along, plug inflow 4.5 mm/s at x-, p = 0 at x+, four no-slip walls, ν = 1e-6 m²/s,
//! Δt = 1e-6 s from rest; 50 steps at n = 32 (131 072 cells), 20 at n = 64 (1 048 576)).
//! Tolerances as OpenFOAM's: pressure 1e-6 relative residual (OpenFOAM: GAMG tolerance
//! 1e-6, relTol 0.05 then 0), momentum 1e-7. Ignored by default (takes ~2 min):
//!
//! `cargo test --release -p colloidem-fluid --test throughput -- --ignored --nocapture`
//!
//! Prints wall and CPU seconds per step (mean of steps 2…N, like OpenFOAM's table) and
//! cell-updates per second = cells / (s/step), for 1 and 2 threads, and for 1 thread
//! with new particle fields every step (the coupled case: operators rebuilt per step).

use std::time::Instant;

use colloidem_core::Vec3;
use colloidem_fluid::Grid;
use colloidem_fluid::solver::{Boundary, Face, FluidConfig, FluidSolver, Schedule, SolverSettings};

fn duct(n: usize) -> FluidSolver {
    let grid = Grid::new(
        Vec3::zeros(),
        Vec3::new(80e-6, 20e-6, 20e-6),
        [4 * n, n, n],
        [false; 3],
    )
    .unwrap();
    let settings = SolverSettings {
        pressure_tolerance: 1e-6,
        momentum_tolerance: 1e-7,
        ..Default::default()
    };
    let cfg = FluidConfig::new(grid, 1e-3, 1000.0)
        .with_boundary(Boundary::VelocityInlet {
            face: Face::XMinus,
            velocity: Schedule::constant(4.5e-3),
        })
        .with_boundary(Boundary::PressureOutlet {
            face: Face::XPlus,
            pressure: 0.0,
        })
        .with_settings(settings);
    FluidSolver::new(cfg, &[]).unwrap()
}

/// CPU time of all threads of this process, s (Linux: /proc/self/task/*/schedstat).
fn cpu_seconds() -> f64 {
    let mut ns = 0u64;
    if let Ok(dir) = std::fs::read_dir("/proc/self/task") {
        for e in dir.flatten() {
            if let Ok(s) = std::fs::read_to_string(e.path().join("schedstat")) {
                ns += s
                    .split_whitespace()
                    .next()
                    .and_then(|v| v.parse::<u64>().ok())
                    .unwrap_or(0);
            }
        }
    }
    ns as f64 * 1e-9
}

fn load1() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().map(String::from))
        .unwrap_or_default()
}

#[test]
#[ignore]
fn icofoam_duct_throughput() {
    println!(
        "| cells | threads | load1 | wall s/step | CPU s/step | cell-updates/s (wall) | p iters/step | U iters/step | Δp after N steps (Pa) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for (n, steps) in [(32usize, 50usize), (64, 20)] {
        for (threads, coupled) in [(1usize, false), (2, false), (1, true)] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let load = load1();
                let mut s = duct(n);
                let cells = s.grid().len();
                // coupled: new particle fields every step (voidage 0.9–1, exchange), so the
                // operators and multigrid hierarchies are rebuilt in every step
                let (mut eps, k, up) = (vec![1.0; cells], vec![1e5; cells], vec![Vec3::zeros(); cells]);
                let dt = 1e-6;
                let (mut wall, mut cpu, mut pit, mut uit) = (0.0, 0.0, 0usize, 0usize);
                let mut t = 0.0;
                for step in 0..steps {
                    let (w0, c0) = (Instant::now(), cpu_seconds());
                    if coupled {
                        for (c, e) in eps.iter_mut().enumerate() {
                            *e = 1.0 - 0.1 * (((c + step) % 7) as f64 / 7.0);
                        }
                        s.set_particle_fields(&eps, &k, &up).unwrap();
                    }
                    let r = s.step(dt, t).unwrap();
                    let (w, c) = (w0.elapsed().as_secs_f64(), cpu_seconds() - c0);
                    t += dt;
                    if step > 0 {
                        wall += w;
                        cpu += c;
                        pit += r.pressure_iterations;
                        uit += r.momentum_iterations;
                    }
                }
                let m = (steps - 1) as f64;
                println!(
                    "| {cells}{} | {threads} | {load} | {:.4} | {:.4} | {:.3e} | {:.1} | {:.1} | {:.4} |",
                    if coupled { " coupled" } else { "" },
                    wall / m,
                    cpu / m,
                    cells as f64 / (wall / m),
                    pit as f64 / m,
                    uit as f64 / m,
                    s.pressure_drop()
                );
            });
        }
    }
}
