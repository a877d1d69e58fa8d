//! Results do not depend on the number of threads (fixed-block reductions, race-free
//! sweeps): a case large enough for every parallel path, run on 1, 2 and 3 threads, must
//! give bitwise identical fields.

mod common;

use colloidem_core::Vec3;
use colloidem_core::walls::{Wall, WallShape};
use colloidem_fluid::Grid;
use colloidem_fluid::solver::{Boundary, Face, FluidConfig, FluidSolver, PorousZone, Schedule};
use common::{MU, RHO, UBAR};

fn run(threads: usize) -> (Vec<Vec3>, Vec<f64>, Vec<f64>) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        // 48 × 24 × 20 = 23 040 cells (above the parallel threshold of 16 384)
        let grid = Grid::new(
            Vec3::zeros(),
            Vec3::new(96e-6, 48e-6, 40e-6),
            [48, 24, 20],
            [false, false, true],
        )
        .unwrap();
        let pillar = Wall::new(
            "pillar",
            WallShape::Pillar {
                axis: 2,
                centre: [40e-6, 20e-6],
                half_width: [5e-6, 6e-6],
                from: -1.0,
                to: 1.0,
            },
        )
        .unwrap();
        let cfg = FluidConfig::new(grid.clone(), MU, RHO)
            .with_boundary(Boundary::VelocityInlet {
                face: Face::XMinus,
                velocity: Schedule::constant(UBAR),
            })
            .with_boundary(Boundary::PressureOutlet {
                face: Face::XPlus,
                pressure: 0.0,
            })
            .with_porous(PorousZone {
                lo: Vec3::new(80e-6, -1.0, -1.0),
                hi: Vec3::new(86e-6, 1.0, 1.0),
                resistance: 1e8,
            });
        let mut s = FluidSolver::new(cfg, &[pillar]).unwrap();
        let n = grid.len();
        let mut t = 0.0;
        let mut residuals = Vec::new();
        for step in 0..4 {
            let eps: Vec<f64> = (0..n)
                .map(|c| 1.0 - 0.3 * (((c * 7 + step * 13) % 101) as f64 / 101.0))
                .collect();
            let k: Vec<f64> = eps.iter().map(|e| 1e6 * (1.0 - e)).collect();
            let up: Vec<Vec3> = (0..n)
                .map(|c| Vec3::new(1e-4 * ((c % 5) as f64), 0.0, -1e-5))
                .collect();
            s.set_particle_fields(&eps, &k, &up).unwrap();
            let r = s.step(2e-6, t).unwrap();
            t += 2e-6;
            residuals.push(r.residual);
        }
        (s.cell_velocity().to_vec(), s.pressure().to_vec(), residuals)
    })
}

#[test]
fn fields_are_bitwise_identical_for_any_thread_count() {
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
    assert!(one.0.iter().any(|u| u.x > 0.0));
}
