use colloidem_core::Vec3;
use colloidem_fluid::Grid;
use colloidem_fluid::solver::{Boundary, Face, FluidConfig, FluidSolver, Schedule, SolverSettings};
#[test]
#[ignore]
fn prof_coupled() {
    let n = 32;
    let grid = Grid::new(Vec3::zeros(), Vec3::new(80e-6, 20e-6, 20e-6), [4 * n, n, n], [false; 3]).unwrap();
    let settings = SolverSettings { pressure_tolerance: 1e-6, momentum_tolerance: 1e-7, ..Default::default() };
    let cfg = FluidConfig::new(grid, 1e-3, 1000.0)
        .with_boundary(Boundary::VelocityInlet { face: Face::XMinus, velocity: Schedule::constant(4.5e-3) })
        .with_boundary(Boundary::PressureOutlet { face: Face::XPlus, pressure: 0.0 })
        .with_settings(settings);
    let mut s = FluidSolver::new(cfg, &[]).unwrap();
    let cells = s.grid().len();
    let (mut eps, k, up) = (vec![1.0; cells], vec![1e5; cells], vec![Vec3::zeros(); cells]);
    let mut t = 0.0;
    for step in 0..40 {
        for (c, e) in eps.iter_mut().enumerate() { *e = 1.0 - 0.1 * (((c + step) % 7) as f64 / 7.0); }
        s.set_particle_fields(&eps, &k, &up).unwrap();
        s.step(1e-6, t).unwrap();
        t += 1e-6;
    }
}
