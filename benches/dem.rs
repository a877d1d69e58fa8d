//! Criterion tracking benchmarks of the DEM engine (small and fast; the side-by-side
//! comparison with LIGGGHTS is `benches/compare_liggghts.sh`, results in
//! `benches/RESULTS.md`).
//!
//! `cargo bench -p colloidem-core --bench dem -- --quick` (a separate `CARGO_TARGET_DIR`
//! keeps the bench build apart from the tests')
//!
//! The case is the LIGGGHTS comparison's model (d = 5 µm, Hertz + tangential history +
//! rolling friction, E = 3.6e6 Pa, ν = 0.45, e = 0.95, μ = 0.5, μ_r = 0.1, dt = 1e-8 s,
//! gravity 7.2e4 m/s² without buoyancy, x,y periodic, a wall at z = 0) on a simple-cubic
//! lattice bed compressed by 0.2 % of d, so every particle starts with its 6 (bottom
//! layer: 5 + the wall) contacts — about the 5 contacts per particle of the settled bed.
//! Throughput is reported per particle (criterion's "elements" = particle-steps).

use std::hint::black_box;
use std::time::Duration;

use colloidem_core::Vec3;
use colloidem_core::domain::Domain;
use colloidem_core::interactions::InteractionSpec;
use colloidem_core::materials::{self, Material};
use colloidem_core::neighbor::NeighborList;
use colloidem_core::properties::{WaterConfig, ZetaModel};
use colloidem_core::simulation::{LubricationSpec, Simulation, SimulationConfig, WallSpec};
use colloidem_core::species::Species;
use colloidem_core::units::kelvin;
use colloidem_core::walls::WallShape;
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};

const D: f64 = 5e-6;
/// Lattice spacing: overlap 0.2 % of d (0.4 % of a, inside the insertion tolerance).
const SPACING: f64 = D * (1.0 - 0.002);

fn material(name: &str, zeta_mv: f64) -> Material {
    let mut m = materials::get(name).expect("built-in material");
    m.zeta = ZetaModel::Fixed(zeta_mv * 1e-3);
    m.mechanical.young = 3.6e6;
    m.mechanical.poisson = 0.45;
    m.mechanical.restitution = 0.95;
    m.mechanical.friction = 0.5;
    m.mechanical.rolling_friction = 0.1;
    m.mechanical.density = 1000.0;
    m
}

fn config(n: [usize; 3], colloid_and_lubrication: bool) -> SimulationConfig {
    let mut medium = WaterConfig::new(kelvin(20.0), 100.0);
    medium.density = Some(1e-12); // no buoyancy, as LIGGGHTS' fix gravity
    let hi = Vec3::new(
        n[0] as f64 * SPACING,
        n[1] as f64 * SPACING,
        2.0 * n[2] as f64 * SPACING,
    );
    SimulationConfig {
        medium,
        species: vec![Species::hard("bed", D, material("aps", -37.0)).expect("species")],
        walls: vec![WallSpec {
            name: "floor".into(),
            shape: WallShape::Plane {
                point: Vec3::zeros(),
                normal: Vec3::new(0.0, 0.0, 1.0),
            },
            material: material("pdms", -23.0),
            contact_only: false,
        }],
        domain: Domain::new(Vec3::zeros(), hi, [true, true, false]).expect("box"),
        interactions: colloid_and_lubrication.then(|| InteractionSpec {
            hamaker_pp: Some(1.4e-20),
            hamaker_pw: Some(0.6e-20),
            ..Default::default()
        }),
        lubrication: colloid_and_lubrication.then_some(LubricationSpec {
            explicit: false,
            min_gap: 1e-9,
            range: None,
        }),
        flow: None,
        gravity: Vec3::new(0.0, 0.0, -7.2e4),
        dt: 1e-8,
        seed: 1,
        skin: Some(0.25 * D),
        allow_unstable_dt: false,
        inertia_scale: 1.0,
        events: None,
        brownian: Default::default(),
        wall_mobility: Default::default(),
    }
}

fn lattice(n: [usize; 3]) -> Vec<Vec3> {
    let a = 0.5 * D;
    let mut x = Vec::with_capacity(n[0] * n[1] * n[2]);
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                x.push(Vec3::new(
                    (i as f64 + 0.5) * SPACING,
                    (j as f64 + 0.5) * SPACING,
                    a - 0.004 * a + k as f64 * SPACING,
                ));
            }
        }
    }
    x
}

fn bed(n: [usize; 3], colloid_and_lubrication: bool) -> Simulation {
    let mut sim = Simulation::new(config(n, colloid_and_lubrication)).expect("simulation");
    sim.add_particles(0, &lattice(n), None).expect("lattice");
    sim.step(1).expect("warm-up step"); // neighbour build, first forces, histories
    sim
}

fn steps(c: &mut Criterion) {
    let mut g = c.benchmark_group("dem_step");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    for (name, n, cl) in [
        ("contact", [10, 10, 10], false),
        ("xdlvo_lubrication", [10, 10, 10], true),
        ("contact", [20, 20, 10], false),
    ] {
        let count = n[0] * n[1] * n[2];
        let mut sim = bed(n, cl);
        g.throughput(Throughput::Elements(count as u64));
        g.bench_function(BenchmarkId::new(name, count), |b| {
            b.iter(|| sim.step(black_box(1)).expect("step"))
        });
    }
    g.finish();
}

fn neighbor_build(c: &mut Criterion) {
    let n = [20, 20, 10];
    let cfg = config(n, false);
    let x = lattice(n);
    let radii = vec![0.5 * D; x.len()];
    let mut list = NeighborList::new(0.25 * D).expect("list");
    let mut g = c.benchmark_group("neighbor_build");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    g.throughput(Throughput::Elements(x.len() as u64));
    g.bench_function(BenchmarkId::from_parameter(x.len()), |b| {
        b.iter(|| {
            list.build(&cfg.domain, black_box(&x), &radii, 0.0)
                .expect("build")
        })
    });
    g.finish();
}

criterion_group!(benches, steps, neighbor_build);
criterion_main!(benches);
