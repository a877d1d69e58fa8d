//! Cost of the coupling (voidage + drag + interpolation) against the DEM step, on a
//! study-sized suspension: ~9k spheres of 5 µm at φ = 0.1 in a periodic box of 12³
//! cells of 3 d. Ignored by default (timing, not a check):
//!
//! `cargo test --release -p colloidem-fluid --test overhead -- --ignored --nocapture`
//!
//! Prints per DEM step: the DEM step alone (pair loop, neighbour list, integration), the
//! particle side of the coupling (interpolation of the held fields and the drag law at
//! every step), the exchange without the fluid solve (voidage, smoothing, drag
//! coefficients with the self-induced correction, deposition; every `every` steps) and
//! the fluid step, and the overhead relative to the DEM step.

mod coupled;

use std::time::Instant;

use colloidem_core::Vec3;
use colloidem_core::flow::{CouplingView, FluidCoupling};
use colloidem_fluid::drag::DragLaw;
use colloidem_fluid::smoothing::SmoothingScheme;
use coupled::{Case, body_force, build, fluid};

#[test]
#[ignore]
fn coupling_overhead_against_the_dem_step() {
    let d = 5e-6;
    let every = 20u64;
    let case = Case {
        d,
        cells: 12,
        h: 3.0 * d,
        positions: vec![],
        drag: DragLaw::Gidaspow,
        smoothing_length: Some(3.0 * d),
        smoothing_scheme: SmoothingScheme::Implicit,
        correction: true,
        every,
    };
    let (mut sim, _) = build(&case, 0.1);
    sim.step(1).unwrap();
    let steps = 200;
    // the DEM alone: the same particles without the fluid
    let mut dem = colloidem_core::simulation::Simulation::new(sim.config().clone()).unwrap();
    dem.add_particles(0, &sim.particles().x, None).unwrap();
    dem.step(1).unwrap();
    let t0 = Instant::now();
    dem.step(steps).unwrap();
    let t_dem = t0.elapsed().as_secs_f64() / steps as f64;

    let p = sim.particles();
    let n = p.len();
    let a: Vec<f64> = p.radius.clone();
    let view = CouplingView {
        x: &p.x,
        v: &p.v,
        w: &p.w,
        hydrodynamic_radius: &a,
        mass: &p.mass,
        dt: sim.config().dt,
        viscosity: sim.water().viscosity,
        exact_drag: false,
    };
    let (eta, rho_f, dt) = (sim.water().viscosity, sim.water().density, sim.config().dt);
    let f = body_force(&case, n as f64, rho_f);
    let mut coupled = fluid(&case, f, eta, rho_f, dt);
    let mut bare = fluid(&case, f, eta, rho_f, dt);
    let (mut force, mut torque) = (vec![Vec3::zeros(); n], vec![Vec3::zeros(); n]);
    let mut damping = vec![0.0; n];
    let reps = 10;
    // after an exchange, as in a run: the drag held for each particle
    coupled.exchange(&view, 0.0).unwrap();
    let t0 = Instant::now();
    for _ in 0..reps {
        coupled.add_forces(&view, &mut force, &mut torque, &mut damping);
    }
    let t_forces = t0.elapsed().as_secs_f64() / reps as f64;
    let t0 = Instant::now();
    for r in 0..reps {
        coupled.exchange(&view, r as f64 * dt).unwrap();
    }
    let t_exchange = t0.elapsed().as_secs_f64() / reps as f64;
    // the fluid solve alone: the same exchange without particles (fields uniform)
    let empty = CouplingView {
        x: &[],
        v: &[],
        w: &[],
        hydrodynamic_radius: &[],
        mass: &[],
        dt,
        viscosity: eta,
        exact_drag: false,
    };
    let t0 = Instant::now();
    for r in 0..reps {
        bare.exchange(&empty, r as f64 * dt).unwrap();
    }
    let t_fluid = t0.elapsed().as_secs_f64() / reps as f64;
    let t_particles_exchange = (t_exchange - t_fluid).max(0.0);
    let overhead = t_forces + t_particles_exchange / every as f64;
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "{n} particles, {} cells, every = {every}, load {}",
        12usize.pow(3),
        load.trim()
    );
    println!("DEM step                         {:.3e} s", t_dem);
    println!("add_forces (every step)          {:.3e} s", t_forces);
    println!(
        "exchange without the fluid solve {:.3e} s (every {every} steps)",
        t_particles_exchange
    );
    println!(
        "fluid step                       {:.3e} s (every {every} steps)",
        t_fluid
    );
    println!(
        "coupling overhead per DEM step   {:.3e} s = {:.1} % of the DEM step",
        overhead,
        100.0 * overhead / t_dem
    );
}
