//! The overlap relaxation (`colloidem_core::relax`): two spheres pressed 3 % of a radius
//! into each other come apart to the target, symmetrically, down the Hertz energy.

use colloidem_core::Vec3;
use colloidem_core::domain::Domain;
use colloidem_core::materials;
use colloidem_core::properties::WaterConfig;
use colloidem_core::simulation::{Simulation, SimulationConfig};
use colloidem_core::species::Species;
use colloidem_core::units::kelvin;

const A: f64 = 2.5e-6;

fn pair(overlap: f64) -> Simulation {
    let cfg = SimulationConfig {
        medium: WaterConfig::new(kelvin(20.0), 100.0),
        species: vec![Species::hard("ps", 2.0 * A, materials::get("aps").unwrap()).unwrap()],
        walls: Vec::new(),
        domain: Domain::new(Vec3::zeros(), Vec3::new(40e-6, 40e-6, 40e-6), [true; 3]).unwrap(),
        interactions: None,
        lubrication: None,
        flow: None,
        gravity: Vec3::zeros(),
        dt: 1e-10,
        seed: 1,
        skin: None,
        allow_unstable_dt: false,
        inertia_scale: 1.0,
        events: None,
        brownian: Default::default(),
        wall_mobility: Default::default(),
    };
    let mut sim = Simulation::new(cfg).unwrap();
    let c = Vec3::new(20e-6, 20e-6, 20e-6);
    let half = Vec3::new(A - 0.5 * overlap * A, 0.0, 0.0);
    sim.add_particles_overlapping(0, &[c - half, c + half], None, 0.05)
        .unwrap();
    sim
}

/// From 3 % to at most 0.1 %: the target reached (the pair not thrown apart), the pair's centre unmoved (equal and
/// opposite forces, equal masses), the energy down to the Hertz energy of what is left,
/// 8/15 Y* √R* δ^{5/2}. An unreachable iteration budget is an error naming it, and leaves
/// the positions as they were. Seen failing with the pair force's sign reversed.
#[test]
fn overlapping_pair_relaxes_to_its_target() {
    let mut sim = pair(0.03);
    let before = sim.particles().x.clone();
    let r = sim.relax_overlaps(1e-3, 10_000).unwrap();
    let x = &sim.particles().x;
    let gap = (x[1] - x[0]).norm() - 2.0 * A;
    // within the target, and not thrown apart (FIRE may stop just past contact)
    assert!((-1e-3 * A..1e-3 * A).contains(&gap), "gap {gap:e} m");
    let centre = (x[0] + x[1]) * 0.5 - (before[0] + before[1]) * 0.5;
    assert!(
        centre.norm() < 1e-6 * A,
        "the pair's centre moved {:e} m",
        centre.norm()
    );
    assert!((r.initial_max_overlap - 0.03).abs() < 1e-9);
    assert!(r.final_max_overlap <= 1e-3);
    let hertz = &sim.pair_model(0, 0).hertz;
    assert!((r.initial_energy / hertz.elastic_energy(0.03 * A) - 1.0).abs() < 1e-9);
    let left = hertz.elastic_energy(-gap);
    assert!((r.final_energy - left).abs() <= 1e-9 * left.max(1e-30));
    assert!(r.iterations > 1);

    let mut stuck = pair(0.03);
    let err = stuck.relax_overlaps(1e-3, 2).unwrap_err().to_string();
    assert!(err.contains("max_iterations"), "{err}");
    assert_eq!(stuck.particles().x, pair(0.03).particles().x);
}
