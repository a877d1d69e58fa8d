//! What Brownian motion costs a step (issue 27 §1: at most 15 %): a lubricated bed of
//! 500 nm spheres on an FCC lattice (nearest gaps 25 nm ± 10 nm, twelve lubricated
//! neighbours a sphere, DLVO at 100 mM) in water at rest, stepped with Brownian motion off and on
//! (particle kicks, the lubricated pairs' response, noise and drift) in alternating
//! rounds; prints each round's time per step and the median ratio on/off. Also prints a
//! hash of the state after the off rounds' first run (with `--hash`), to compare the
//! deterministic trajectory between builds; `--dry` runs the bed without lubrication (the
//! particles' kicks alone).
//!
//! ```text
//! cargo run --release -p colloidem-core --example brownian_throughput -- \
//!     [--cells 10] [--steps 200] [--rounds 5] [--threads 1] [--hash] [--dry]
//! ```

use std::f64::consts::PI;
use std::hash::{Hash, Hasher};
use std::time::Instant;

use colloidem_core::Vec3;
use colloidem_core::brownian::Brownian;
use colloidem_core::colloid::Family;
use colloidem_core::domain::Domain;
use colloidem_core::flow::Flow;
use colloidem_core::interactions::InteractionSpec;
use colloidem_core::materials;
use colloidem_core::properties::WaterConfig;
use colloidem_core::simulation::{LubricationSpec, Simulation, SimulationConfig};
use colloidem_core::species::Species;
use colloidem_core::units::kelvin;

const DIAMETER: f64 = 500e-9;

/// The bed of `cells`³ FCC cells with Brownian motion `brownian`, steps of m/γ, and
/// implicit lubrication unless `dry`.
fn bed(cells: usize, brownian: Brownian, dry: bool) -> Simulation {
    let a = 0.5 * DIAMETER;
    let species = Species::hard("p", DIAMETER, materials::get("aps").unwrap()).unwrap();
    let medium = WaterConfig::new(kelvin(20.0), 100.0);
    let water = medium.resolve().unwrap();
    let tau = species.mass() / (6.0 * PI * water.viscosity * a);
    // nearest-neighbour distance 2a + 25 nm
    let cell = (DIAMETER + 25e-9) * 2f64.sqrt();
    let side = cells as f64 * cell;
    let config = SimulationConfig {
        medium,
        species: vec![species],
        walls: Vec::new(),
        domain: Domain::new(Vec3::zeros(), Vec3::repeat(side), [true; 3]).unwrap(),
        interactions: Some(InteractionSpec {
            families: vec![Family::Vdw, Family::Edl],
            ..InteractionSpec::default()
        }),
        lubrication: (!dry).then_some(LubricationSpec {
            min_gap: 1e-9,
            range: None,
            explicit: false,
        }),
        flow: Some(Flow::Quiescent),
        gravity: Vec3::zeros(),
        dt: tau,
        seed: 1,
        skin: None,
        allow_unstable_dt: true,
        inertia_scale: 1.0,
        events: None,
        brownian,
        wall_mobility: Default::default(),
    };
    let mut sim = Simulation::new(config).unwrap();
    let basis = [
        Vec3::new(0.25, 0.25, 0.25),
        Vec3::new(0.75, 0.75, 0.25),
        Vec3::new(0.75, 0.25, 0.75),
        Vec3::new(0.25, 0.75, 0.75),
    ];
    let mut x = Vec::new();
    for i in 0..cells {
        for j in 0..cells {
            for k in 0..cells {
                let o = Vec3::new(i as f64, j as f64, k as f64);
                x.extend(basis.iter().map(|b| (o + b) * cell));
            }
        }
    }
    // each centre moved by up to ±5 nm per axis (a fixed pseudo-random pattern), so that
    // the bed is not at rest without noise
    for (k, xk) in x.iter_mut().enumerate() {
        for axis in 0..3 {
            let u = ((3 * k + axis) as f64 * 0.618_033_988_749_895).fract();
            xk[axis] += (2.0 * u - 1.0) * 5e-9;
        }
    }
    sim.add_particles(0, &x, None).unwrap();
    sim
}

/// Seconds per step over `steps` steps after 20 warm-up steps: in all, in the
/// neighbour builds, in the force loop, in the fluid's forces, and the rest (the kicks,
/// the lubrication sweep and the drift).
fn time_steps(sim: &mut Simulation, steps: u64) -> [f64; 5] {
    sim.step(20).unwrap();
    let before = sim.timings();
    let t = Instant::now();
    sim.step(steps).unwrap();
    let total = t.elapsed().as_secs_f64();
    let after = sim.timings();
    let neighbors = after.neighbors - before.neighbors;
    let pairs = after.pairs - before.pairs;
    let fluid = after.fluid_forces - before.fluid_forces + after.exchange - before.exchange;
    let rest = (after.total - before.total) - neighbors - pairs - fluid;
    [total, neighbors, pairs, fluid, rest].map(|x| x / steps as f64)
}

fn state_hash(sim: &Simulation) -> u64 {
    let p = sim.particles();
    let mut h = std::collections::hash_map::DefaultHasher::new();
    for k in 0..p.len() {
        for v in [p.x[k], p.v[k], p.w[k]] {
            for c in v.iter() {
                c.to_bits().hash(&mut h);
            }
        }
        p.id[k].hash(&mut h);
    }
    h.finish()
}

fn main() {
    let (mut cells, mut steps, mut rounds, mut threads) = (10, 200, 5, 1);
    let (mut hash, mut dry) = (false, false);
    let mut args = std::env::args().skip(1);
    while let Some(k) = args.next() {
        let mut value = || args.next().and_then(|v| v.parse().ok()).expect("a number");
        match k.as_str() {
            "--cells" => cells = value(),
            "--steps" => steps = value() as u64,
            "--rounds" => rounds = value(),
            "--threads" => threads = value(),
            "--hash" => hash = true,
            "--dry" => dry = true,
            _ => panic!("unknown argument {k}"),
        }
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let n = 4 * cells * cells * cells;
        println!("{n} particles, {threads} thread(s), {steps} steps a round");
        let mut ratios = Vec::new();
        for round in 0..rounds {
            let mut off = bed(cells, Brownian::Off, dry);
            let t_off = time_steps(&mut off, steps);
            if hash && round == 0 {
                println!("state hash (off) {:016x}", state_hash(&off));
            }
            let mut on = bed(cells, Brownian::On, dry);
            let t_on = time_steps(&mut on, steps);
            let us = |t: [f64; 5]| t.map(|x| format!("{:.0}", x * 1e6)).join("/");
            println!(
                "round {round}: µs/step (all/neighbours/forces/fluid/kicks+sweep+drift) off {}, on {}: \
                 ratio {:.3}, Brownian share of the off step {:.3}",
                us(t_off),
                us(t_on),
                t_on[0] / t_off[0],
                (t_on[4] - t_off[4]) / t_off[0]
            );
            ratios.push(t_on[0] / t_off[0]);
        }
        ratios.sort_by(f64::total_cmp);
        println!("median ratio on/off {:.3}", ratios[ratios.len() / 2]);
    });
}
