//! Colloids carried by a plane Poiseuille flow over a PDMS wall, with xDLVO forces and
//! implicit lubrication — the DEM engine embedded from Rust alone.
//!
//! `cargo run --release -p colloidem-core --example deposition`

use colloidem_core::Vec3;
use colloidem_core::domain::Domain;
use colloidem_core::flow::Flow;
use colloidem_core::interactions::InteractionSpec;
use colloidem_core::materials;
use colloidem_core::properties::{WaterConfig, ZetaModel};
use colloidem_core::simulation::{
    InsertionTarget, LubricationSpec, Simulation, SimulationConfig, WallSpec,
};
use colloidem_core::species::Species;
use colloidem_core::units::kelvin;
use colloidem_core::walls::WallShape;

fn main() -> colloidem_core::Result<()> {
    let (h, l) = (20e-6, 60e-6);
    let mut ps = materials::get("aps")?;
    ps.zeta = ZetaModel::Fixed(-37e-3);
    ps.mechanical.young = 3.6e6; // the study's reduced modulus: a step of ~10 ns
    let mut pdms = materials::get("pdms")?;
    pdms.zeta = ZetaModel::Fixed(-23e-3);
    let plate = |z: f64, nz: f64, name: &str| WallSpec {
        name: name.into(),
        shape: WallShape::Plane {
            point: Vec3::new(0.0, 0.0, z),
            normal: Vec3::new(0.0, 0.0, nz),
        },
        material: pdms.clone(),
        contact_only: false,
    };
    let mut config = SimulationConfig {
        medium: WaterConfig::new(kelvin(20.0), 100.0),
        species: vec![Species::hard("ps", 4.2e-6, ps)?],
        walls: vec![plate(0.0, 1.0, "bottom"), plate(h, -1.0, "top")],
        domain: Domain::new(Vec3::zeros(), Vec3::new(l, l, h), [true, true, false])?,
        interactions: Some(InteractionSpec {
            hamaker_pp: Some(1.4e-20),
            hamaker_pw: Some(0.6e-20),
            ..Default::default()
        }),
        lubrication: Some(LubricationSpec {
            explicit: false,
            min_gap: 1e-9,
            range: None,
        }),
        flow: Some(Flow::PlanePoiseuille {
            flow_axis: 0,
            normal_axis: 2,
            lo: 0.0,
            hi: h,
            mean: 4.5e-3,
        }),
        gravity: Vec3::new(0.0, 0.0, -9.81),
        dt: 1.0,
        seed: 7,
        skin: None,
        allow_unstable_dt: true,
        inertia_scale: 1.0,
        events: None,
        brownian: Default::default(),
        wall_mobility: Default::default(),
    };
    // ask the engine for its bounds, then run at the suggested step
    let report = Simulation::new(config.clone())?.suggest_timestep(0.01)?;
    println!("time-step bounds: {report:?}");
    config.dt = report.suggested;
    config.allow_unstable_dt = false;
    let mut sim = Simulation::new(config)?;
    let ids = sim.insert_random(
        0,
        Vec3::zeros(),
        Vec3::new(l, l, h),
        InsertionTarget::VolumeFraction(0.05),
        100_000,
    )?;
    println!(
        "inserted {} particles, dt = {:.3e} s",
        ids.len(),
        sim.config().dt
    );
    let start = std::time::Instant::now();
    for _ in 0..10 {
        sim.run_until(sim.time() + 2e-5)?;
        let near_wall = sim
            .particles()
            .x
            .iter()
            .filter(|x| x.z < 2.2e-6 || x.z > h - 2.2e-6)
            .count();
        let contacts: u32 = sim.contact_counts().iter().sum();
        println!(
            "t = {:.2e} s: {near_wall} particles at a wall, {contacts} contacts",
            sim.time()
        );
    }
    let n = sim.particles().len() as f64 * sim.steps() as f64;
    println!("{:.3e} particle-steps/s", n / start.elapsed().as_secs_f64());
    Ok(())
}
