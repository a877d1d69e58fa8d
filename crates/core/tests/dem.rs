//! Engine-level checks of the DEM (issue "DEM engine"): binary collisions through the
//! full step loop, implicit lubrication against the squeeze-film solution, determinism
//! across thread counts.

use colloidem_core::Vec3;
use colloidem_core::domain::Domain;
use colloidem_core::materials;
use colloidem_core::properties::WaterConfig;
use colloidem_core::simulation::{LubricationSpec, Simulation, SimulationConfig, WallSpec};
use colloidem_core::species::Species;
use colloidem_core::units::kelvin;
use colloidem_core::walls::WallShape;

const A: f64 = 2.1e-6;

fn config(restitution: f64, walls: Vec<WallSpec>, dt: f64) -> SimulationConfig {
    let mut ps = materials::get("aps").unwrap();
    ps.mechanical.restitution = restitution;
    ps.mechanical.friction = 0.0;
    ps.mechanical.rolling_friction = 0.0;
    SimulationConfig {
        medium: WaterConfig::new(kelvin(20.0), 100.0),
        species: vec![Species::hard("ps", 2.0 * A, ps).unwrap()],
        walls,
        domain: Domain::new(
            Vec3::new(-20e-6, -20e-6, 0.0),
            Vec3::new(20e-6, 20e-6, 40e-6),
            [false; 3],
        )
        .unwrap(),
        interactions: None,
        lubrication: None,
        flow: None,
        gravity: Vec3::zeros(),
        dt,
        seed: 1,
        skin: None,
        allow_unstable_dt: false,
        inertia_scale: 1.0,
        events: None,
        brownian: Default::default(),
        wall_mobility: Default::default(),
    }
}

fn plane(restitution: f64) -> WallSpec {
    let mut wall = materials::get("pdms").unwrap();
    wall.mechanical.restitution = restitution;
    wall.mechanical.friction = 0.0;
    wall.mechanical.rolling_friction = 0.0;
    WallSpec {
        name: "bottom".into(),
        shape: WallShape::Plane {
            point: Vec3::zeros(),
            normal: Vec3::new(0.0, 0.0, 1.0),
        },
        material: wall,
        contact_only: false,
    }
}

/// Head-on collision of two equal spheres at relative speed `speed`; returns the
/// achieved restitution.
fn pair_restitution(e: f64, speed: f64) -> f64 {
    let probe = Simulation::new(config(e, vec![], 1e-12)).unwrap();
    let tc = probe.pair_model(0, 0).hertz.collision_time(speed);
    let mut sim = Simulation::new(config(e, vec![], tc / 200.0)).unwrap();
    let z = 20e-6;
    let gap = 0.2 * A;
    sim.add_particles(
        0,
        &[
            Vec3::new(-(A + gap / 2.0), 0.0, z),
            Vec3::new(A + gap / 2.0, 0.0, z),
        ],
        Some(&[
            Vec3::new(speed / 2.0, 0.0, 0.0),
            Vec3::new(-speed / 2.0, 0.0, 0.0),
        ]),
    )
    .unwrap();
    sim.run_until(gap / speed + 3.0 * tc).unwrap();
    let p = sim.particles();
    let (i0, i1) = if p.id[0] == 0 { (0, 1) } else { (1, 0) };
    (p.v[i1].x - p.v[i0].x) / speed
}

#[test]
fn pair_collision_restitution_within_one_percent() {
    for e in [0.6, 0.95] {
        for v in [0.01, 0.1] {
            let achieved = pair_restitution(e, v);
            assert!(
                (achieved / e - 1.0).abs() < 0.01,
                "e = {e}, v = {v}: achieved {achieved}"
            );
        }
    }
}

#[test]
fn wall_collision_restitution_within_one_percent() {
    for e in [0.6, 0.95] {
        let speed = 0.05;
        let probe = Simulation::new(config(e, vec![plane(e)], 1e-12)).unwrap();
        let tc = probe.wall_model(0, 0).hertz.collision_time(speed);
        let mut sim = Simulation::new(config(e, vec![plane(e)], tc / 200.0)).unwrap();
        let z0 = A * 1.1;
        sim.add_particles(
            0,
            &[Vec3::new(0.0, 0.0, z0)],
            Some(&[Vec3::new(0.0, 0.0, -speed)]),
        )
        .unwrap();
        sim.run_until((z0 - A) / speed + 3.0 * tc).unwrap();
        let achieved = sim.particles().v[0].z / speed;
        assert!(
            (achieved / e - 1.0).abs() < 0.01,
            "e = {e}: achieved {achieved}"
        );
    }
}

#[test]
fn momentum_conserved_in_pair_collision() {
    let mut sim = Simulation::new(config(0.6, vec![], 2e-11)).unwrap();
    sim.add_particles(
        0,
        &[
            Vec3::new(-A * 1.05, 0.0, 20e-6),
            Vec3::new(A * 1.05, 1e-7, 20e-6),
        ],
        Some(&[Vec3::new(0.03, 0.0, 0.0), Vec3::new(-0.01, 0.0, 0.0)]),
    )
    .unwrap();
    let p0 = sim.particles().momentum();
    sim.step(2000).unwrap();
    let p1 = sim.particles().momentum();
    assert!((p1 - p0).norm() <= 1e-12 * p0.norm(), "{p0} → {p1}");
}

/// A sphere pushed toward a wall by a constant force F through a viscous film closes
/// the gap as D(t) = D0 exp(−F t / (6π η a²)) (quasi-steady Reynolds lubrication,
/// SPEC §2.6); the implicit damper must follow it at a step ≥ 20× the explicit bound.
#[test]
fn implicit_lubrication_follows_squeeze_film_solution() {
    let d0 = 200e-9;
    let mut cfg = config(0.6, vec![plane(0.6)], 1.0);
    cfg.species[0].material.mechanical.density = 2000.0;
    cfg.lubrication = Some(LubricationSpec {
        explicit: false,
        min_gap: 1e-12,
        range: Some(1e-6),
    });
    // body force through gravity on the buoyant mass: F = (ρ_p − ρ_f) V g
    let g = 9.81e4;
    cfg.gravity = Vec3::new(0.0, 0.0, -g);
    let eta = cfg.medium.resolve().unwrap().viscosity;
    let rho_f = cfg.medium.resolve().unwrap().density;
    let volume = 4.0 / 3.0 * std::f64::consts::PI * A.powi(3);
    let (m, force) = (2000.0 * volume, (2000.0 - rho_f) * volume * g);
    let c = |d: f64| 6.0 * std::f64::consts::PI * eta * A * A / d;
    // explicit stability needs dt < m/c at the smallest gap reached (≈ D0/20 after 3 e-folds)
    let explicit_bound = m / c(d0 / 20.0);
    cfg.dt = 20.0 * explicit_bound;
    // the step is above the contact bounds of this soft-free test, but no contact occurs
    cfg.allow_unstable_dt = true;
    let mut sim = Simulation::new(cfg).unwrap();
    sim.add_particles(0, &[Vec3::new(0.0, 0.0, A + d0)], None)
        .unwrap();
    let tau = 6.0 * std::f64::consts::PI * eta * A * A / force; // e-folding time per unit ln D
    for k in 1..=3 {
        sim.run_until(k as f64 * tau).unwrap();
        let gap = sim.particles().x[0].z - A;
        let expected = d0 * (-sim.time() / tau).exp();
        assert!(
            (gap / expected - 1.0).abs() < 0.02,
            "t = {:e}: gap {gap:e}, expected {expected:e}",
            sim.time()
        );
    }
}

#[test]
fn identical_state_for_one_and_two_threads() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut cfg = config(0.6, vec![plane(0.6)], 2e-10);
            cfg.domain = Domain::new(
                Vec3::zeros(),
                Vec3::new(120e-6, 120e-6, 60e-6),
                [true, true, false],
            )
            .unwrap();
            cfg.gravity = Vec3::new(0.0, 0.0, -9.81e4);
            let mut sim = Simulation::new(cfg).unwrap();
            let mut x = Vec::new();
            let s = 2.0 * A * 1.15;
            for i in 0..24 {
                for j in 0..24 {
                    for k in 0..5 {
                        let jitter = ((i * 31 + j * 17 + k * 7) % 13) as f64 * 1e-8;
                        x.push(Vec3::new(
                            (i as f64 + 0.5) * s * 0.999 + jitter,
                            (j as f64 + 0.5) * s * 0.999,
                            A * 1.05 + k as f64 * s,
                        ));
                    }
                }
            }
            let v: Vec<Vec3> = (0..x.len())
                .map(|i| {
                    Vec3::new(
                        ((i % 7) as f64 - 3.0) * 1e-3,
                        ((i % 5) as f64 - 2.0) * 1e-3,
                        -1e-3,
                    )
                })
                .collect();
            sim.add_particles(0, &x, Some(&v)).unwrap();
            sim.step(300).unwrap();
            let p = sim.particles();
            let mut state: Vec<(u64, [u64; 3])> = (0..p.len())
                .map(|i| {
                    (
                        p.id[i],
                        [p.x[i].x.to_bits(), p.x[i].y.to_bits(), p.x[i].z.to_bits()],
                    )
                })
                .collect();
            state.sort();
            state
        })
    };
    let one = run(1);
    assert!(one.len() > colloidem_core::forces::PARALLEL_THRESHOLD);
    assert_eq!(one, run(2));
}

fn soft_config(density: f64, friction: f64, rolling: f64) -> SimulationConfig {
    // the study's reduced modulus (3.6 MPa) allows a step of tens of ns
    let mut cfg = config(0.6, vec![plane(0.6)], 1.0);
    let m = &mut cfg.species[0].material.mechanical;
    m.young = 3.6e6;
    m.density = density;
    m.friction = friction;
    m.rolling_friction = rolling;
    let w = &mut cfg.walls[0].material.mechanical;
    w.friction = friction;
    w.rolling_friction = rolling;
    cfg.domain = Domain::new(
        Vec3::new(-1e-3, -20e-6, 0.0),
        Vec3::new(1e-3, 20e-6, 40e-6),
        [true, true, false],
    )
    .unwrap();
    cfg
}

fn with_suggested_dt(mut cfg: SimulationConfig) -> SimulationConfig {
    cfg.allow_unstable_dt = true;
    let dt = Simulation::new(cfg.clone())
        .unwrap()
        .suggest_timestep(0.01)
        .unwrap()
        .suggested;
    cfg.dt = dt;
    cfg.allow_unstable_dt = false;
    cfg
}

/// Acceleration along x from three samples of x(t) at equal spacing τ: (x2 − 2x1 + x0)/τ².
fn acceleration_along_x(sim: &mut Simulation, tau: f64) -> f64 {
    let mut x = [0.0; 3];
    for s in &mut x {
        *s = sim.particles().x[0].x;
        let t = sim.time() + tau;
        sim.run_until(t).unwrap();
    }
    (x[2] - 2.0 * x[1] + x[0]) / (tau * tau)
}

/// A sphere on an incline (gravity tilted by θ, rolling locked by a large μ_r) sticks
/// for tan θ < μ and slides with a = g' (sin θ − μ cos θ) above, g' the buoyant gravity.
#[test]
fn incline_sticks_below_friction_angle_and_slides_above() {
    let (mu, g0, rho) = (0.5, 9.81e4, 2000.0);
    for tan_theta in [0.4, 0.7] {
        let theta: f64 = f64::atan(tan_theta);
        let mut cfg = soft_config(rho, mu, 10.0);
        cfg.gravity = Vec3::new(g0 * theta.sin(), 0.0, -g0 * theta.cos());
        let cfg = with_suggested_dt(cfg);
        let g_buoyant = g0 * (1.0 - cfg.medium.resolve().unwrap().density / rho);
        let mut sim = Simulation::new(cfg).unwrap();
        sim.add_particles(0, &[Vec3::new(0.0, 0.0, A)], None)
            .unwrap();
        sim.run_until(2e-4).unwrap(); // settle into the contact
        let a = acceleration_along_x(&mut sim, 1e-4);
        let expected = if tan_theta < mu {
            0.0
        } else {
            g_buoyant * (theta.sin() - mu * theta.cos())
        };
        // sticking: |a| below 0.1 % of the driving g' sin θ; sliding: within 2 %
        // (the tangential damper and the finite contact stiffness perturb the rate)
        if expected == 0.0 {
            assert!(
                a.abs() < 1e-3 * g_buoyant * theta.sin(),
                "tan θ = {tan_theta}: a = {a}"
            );
        } else {
            assert!(
                (a / expected - 1.0).abs() < 0.02,
                "tan θ = {tan_theta}: a = {a}, expected {expected}"
            );
        }
    }
}

/// A sphere rolling without slip on a plane decelerates at (5/7) μ_r g' (SPEC §1.3:
/// torque μ_r F_n R*, R* = a at a wall).
#[test]
fn rolling_friction_decelerates_at_predicted_rate() {
    let (mu_r, g0, rho) = (0.05, 9.81e4, 2000.0);
    let mut cfg = soft_config(rho, 0.5, mu_r);
    cfg.gravity = Vec3::new(0.0, 0.0, -g0);
    let cfg = with_suggested_dt(cfg);
    let g_buoyant = g0 * (1.0 - cfg.medium.resolve().unwrap().density / rho);
    let mut sim = Simulation::new(cfg).unwrap();
    sim.add_particles(0, &[Vec3::new(0.0, 0.0, A)], None)
        .unwrap();
    sim.run_until(2e-4).unwrap();
    // launch it rolling: v = 0.5 m/s, ω = v/a about +y (it stops after v/|a| ≈ 0.3 ms,
    // well after the 50 µs window below)
    let v0 = 0.5;
    let mut cfg2 = sim.config().clone();
    cfg2.seed = 2;
    let x0 = sim.particles().x[0];
    let mut rolling = Simulation::new(cfg2).unwrap();
    rolling
        .add_particles(0, &[x0], Some(&[Vec3::new(v0, 0.0, 0.0)]))
        .unwrap();
    rolling
        .set_angular_velocities(&[Vec3::new(0.0, v0 / A, 0.0)])
        .unwrap();
    rolling.run_until(1e-5).unwrap();
    let a = acceleration_along_x(&mut rolling, 2e-5);
    let expected = -5.0 / 7.0 * mu_r * g_buoyant;
    assert!(
        (a / expected - 1.0).abs() < 0.03,
        "a = {a}, expected {expected}"
    );
}

/// Two particles bonded in the primary minimum press into each other until the Hertz
/// force balances the (constant, clamped) adhesion F0:
/// δ = (3 |F0| / (4 Y* √R*))^{2/3}.
#[test]
fn adhered_pair_rests_at_hertz_adhesion_balance() {
    let mut cfg = config(0.6, vec![], 1e-10);
    cfg.interactions = Some(colloidem_core::interactions::InteractionSpec {
        hamaker_pp: Some(1.4e-20),
        ..Default::default()
    });
    cfg.flow = Some(colloidem_core::flow::Flow::Quiescent);
    cfg.domain = Domain::new(
        Vec3::new(-20e-6, -20e-6, -20e-6),
        Vec3::new(20e-6, 20e-6, 20e-6),
        [false; 3],
    )
    .unwrap();
    let cfg = with_suggested_dt(cfg);
    let mut sim = Simulation::new(cfg).unwrap();
    sim.add_particles(0, &[Vec3::new(-A, 0.0, 0.0), Vec3::new(A, 0.0, 0.0)], None)
        .unwrap();
    let model = sim.pair_model(0, 0);
    let f0 = model.colloid.as_ref().unwrap().force(-1e-9);
    assert!(f0 < 0.0, "the PS pair must be adhesive at contact: {f0}");
    let h = model.hertz;
    let expected = (3.0 * f0.abs() / (4.0 * h.y_eff * h.r_eff.sqrt())).powf(2.0 / 3.0);
    sim.run_until(2e-6).unwrap();
    let p = sim.particles();
    let overlap = 2.0 * A - (p.x[1] - p.x[0]).norm();
    assert!(
        (overlap / expected - 1.0).abs() < 0.01,
        "overlap {overlap:e}, expected {expected:e}"
    );
}

/// A particle released just outside a secondary minimum near a wall (DLVO, no gravity,
/// Stokes drag of quiescent water) settles at the minimum's separation.
#[test]
fn particle_settles_in_secondary_minimum() {
    use colloidem_core::colloid::Family;
    use colloidem_core::profile::{ProfileRequest, profile};
    let mut cfg = config(0.6, vec![plane(0.6)], 1e-10);
    cfg.species[0].material.zeta = colloidem_core::properties::ZetaModel::Fixed(-37e-3);
    cfg.walls[0].material.zeta = colloidem_core::properties::ZetaModel::Fixed(-23e-3);
    let spec = colloidem_core::interactions::InteractionSpec {
        families: vec![Family::Vdw, Family::Edl],
        hamaker_pw: Some(0.6e-20),
        ..Default::default()
    };
    cfg.interactions = Some(spec.clone());
    cfg.flow = Some(colloidem_core::flow::Flow::Quiescent);
    let request = ProfileRequest {
        particle: cfg.species[0].material.clone(),
        radius: A,
        other: cfg.walls[0].material.clone(),
        other_radius: None,
        medium: cfg.medium.clone(),
        interactions: spec,
        d_max: 100e-9,
        points: 20000,
    };
    let sec = profile(&request)
        .unwrap()
        .secondary_minimum
        .expect("a secondary minimum");
    let cfg = with_suggested_dt(cfg);
    let mut sim = Simulation::new(cfg).unwrap();
    sim.add_particles(0, &[Vec3::new(0.0, 0.0, A + 1.5 * sec.distance)], None)
        .unwrap();
    sim.run_until(3e-4).unwrap();
    let gap = sim.particles().x[0].z - A;
    assert!(
        (gap / sec.distance - 1.0).abs() < 0.01,
        "gap {gap:e}, minimum at {:e}",
        sec.distance
    );
}

/// A reference microgel (SPEC §1.4) resting on a wall under a body force settles where
/// the multi-Hertz wall law balances its buoyant weight; a pair pressed together by
/// opposite forces settles where the pair law balances them.
#[test]
fn microgels_rest_where_multi_hertz_balances_the_load() {
    use colloidem_core::contact::multi_hertz::{Microgel, MultiHertz};
    let gel = Microgel::reference();
    let mut mat = materials::get("aps").unwrap();
    mat.mechanical.restitution = 0.6;
    mat.mechanical.density = 1100.0;
    let mut cfg = config(0.6, vec![plane(0.6)], 1.0);
    cfg.species = vec![Species::microgel("gel", gel, mat).unwrap()];
    let g = 9.81e5;
    cfg.gravity = Vec3::new(0.0, 0.0, -g);
    cfg.flow = Some(colloidem_core::flow::Flow::Quiescent);
    let cfg = with_suggested_dt(cfg);
    let rho_f = cfg.medium.resolve().unwrap().density;
    let a = gel.shell_diameter / 2.0;
    let load = (1100.0 - rho_f) * 4.0 / 3.0 * std::f64::consts::PI * a.powi(3) * g;
    let law = MultiHertz::wall(
        &gel,
        cfg.walls[0].material.mechanical.young,
        cfg.walls[0].material.mechanical.poisson,
    )
    .unwrap();
    // bisection for F(r) = load on r in (core radius, shell radius)
    let (mut lo, mut hi) = (gel.core_diameter / 2.0 * 0.9, a);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if law.force(mid) > load {
            lo = mid
        } else {
            hi = mid
        }
    }
    let mut sim = Simulation::new(cfg).unwrap();
    sim.add_particles(0, &[Vec3::new(0.0, 0.0, a)], None)
        .unwrap();
    sim.run_until(2e-3).unwrap();
    let z = sim.particles().x[0].z;
    assert!((a - z) > 0.0, "the gel must press into the wall");
    assert!(
        ((a - z) / (a - lo) - 1.0).abs() < 0.01,
        "indentation {:e}, expected {:e}",
        a - z,
        a - lo
    );
}

#[test]
fn microgel_and_hard_sphere_contact_is_refused() {
    use colloidem_core::contact::multi_hertz::Microgel;
    let mut cfg = config(0.6, vec![], 1e-10);
    let mat = materials::get("aps").unwrap();
    cfg.species
        .push(Species::microgel("gel", Microgel::reference(), mat).unwrap());
    let e = Simulation::new(cfg).err().expect("refused").to_string();
    assert!(e.contains("not modelled"), "{e}");
}

/// Contact duration (steps with an overlap × dt) and kinetic energy of a head-on pair
/// collision through the engine, LIGGGHTS's case (../shared/peers/liggghts/collision:
/// d = 4.2 µm PS, Y = 3.6 GPa, ν = 0.45, dt = 1e-10 s).
fn collision_through_engine(e: f64, speed: f64) -> (f64, f64) {
    let dt = 1e-10;
    let mut cfg = config(e, vec![], dt);
    cfg.allow_unstable_dt = false;
    let mut sim = Simulation::new(cfg).unwrap();
    let gap = speed * 2e-7;
    sim.add_particles(
        0,
        &[
            Vec3::new(-(A + gap / 2.0), 0.0, 20e-6),
            Vec3::new(A + gap / 2.0, 0.0, 20e-6),
        ],
        Some(&[
            Vec3::new(speed / 2.0, 0.0, 0.0),
            Vec3::new(-speed / 2.0, 0.0, 0.0),
        ]),
    )
    .unwrap();
    let e0 = sim.particles().kinetic_energy();
    let mut in_contact = 0u64;
    for _ in 0..4000 {
        sim.step(1).unwrap();
        if sim.contact_counts()[0] > 0 {
            in_contact += 1;
        }
    }
    (
        in_contact as f64 * dt,
        sim.particles().kinetic_energy() / e0,
    )
}

#[test]
fn elastic_contact_duration_and_energy_through_engine() {
    for speed in [0.01, 0.1] {
        let probe = Simulation::new(config(1.0, vec![], 1e-10)).unwrap();
        let tc = probe.pair_model(0, 0).hertz.collision_time(speed);
        let (duration, energy_ratio) = collision_through_engine(1.0, speed);
        // duration counted in whole steps: resolution dt = 1e-10 s ≈ 0.2 % of t_c
        assert!(
            (duration / tc - 1.0).abs() < 0.01,
            "v = {speed}: {duration:e} vs t_c {tc:e}"
        );
        // elastic: kinetic energy after the collision within 0.1 %
        assert!(
            (energy_ratio - 1.0).abs() < 1e-3,
            "v = {speed}: energy ratio {energy_ratio}"
        );
    }
}

#[test]
fn damped_contact_durations_match_liggghts() {
    // LIGGGHTS 3.8.0, results_collision.md (same particles, dt, gap): durations in s
    for (speed, e, liggghts) in [
        (0.01, 0.6, 7.1425e-8),
        (0.01, 0.95, 6.7501e-8),
        (0.1, 0.6, 4.5057e-8),
        (0.1, 0.95, 4.2589e-8),
    ] {
        let (duration, _) = collision_through_engine(e, speed);
        assert!(
            (duration / liggghts - 1.0).abs() < 0.02,
            "v = {speed}, e = {e}: {duration:e} vs LIGGGHTS {liggghts:e}"
        );
    }
}

/// A falling bed large enough to be reordered for locality (≥ SORT_MIN_PARTICLES) run
/// across a reordering step: a run restarted from an in-memory checkpoint before the
/// reordering ends bit-identical to the uninterrupted one, for 1 and 2 threads.
#[test]
fn restart_and_threads_identical_across_reordering() {
    restart_and_threads_identical(5, false);
}

/// The same with xDLVO colloid forces and implicit lubrication on, in a bed of 8192
/// particles: above the parallel thresholds of the lubrication sweep (several blocks of
/// `lubricated_pairs::LUBRICATION_BLOCK`, pairs across blocks), so the 2-thread restarted
/// run sweeps in parallel; the restart recomputes the lubricated pairs of the checkpoint's
/// force evaluation for its first half-step sweep. (≈ 20 s in release mode.)
#[test]
fn lubricated_colloid_restart_and_threads_identical() {
    restart_and_threads_identical(8, true);
}

/// Restart == uninterrupted and 1 thread == 2 threads (bit-identical state) for a
/// 32 × 32 × `layers` bed, with colloid forces and lubrication if `colloid`.
fn restart_and_threads_identical(layers: usize, colloid: bool) {
    use colloidem_core::integrate;
    use colloidem_core::lubricated_pairs::LUBRICATION_BLOCK;
    use colloidem_core::simulation::{SORT_EVERY, SORT_MIN_PARTICLES};
    let build = || {
        let mut cfg = config(0.6, vec![plane(0.6)], 2e-10);
        cfg.domain = Domain::new(
            Vec3::zeros(),
            Vec3::new(160e-6, 160e-6, 80e-6),
            [true, true, false],
        )
        .unwrap();
        cfg.gravity = Vec3::new(0.0, 0.0, -9.81e5);
        if colloid {
            add_colloid_forces(&mut cfg);
        }
        let mut sim = Simulation::new(cfg.clone()).unwrap();
        let s = 2.0 * A * 1.1;
        let mut x = Vec::new();
        for i in 0..32 {
            for j in 0..32 {
                for k in 0..layers {
                    // reversed order so that the Morton sort really permutes
                    x.push(Vec3::new(
                        (31 - i) as f64 * s * 1.05 + A,
                        (31 - j) as f64 * s * 1.05 + A,
                        A * 1.05 + k as f64 * s,
                    ));
                }
            }
        }
        let v: Vec<Vec3> = (0..x.len())
            .map(|i| {
                Vec3::new(
                    ((i % 7) as f64 - 3.0) * 1e-2,
                    ((i % 5) as f64 - 2.0) * 1e-2,
                    -1e-2,
                )
            })
            .collect();
        sim.add_particles(0, &x, Some(&v)).unwrap();
        (cfg, sim)
    };
    let snapshot = |sim: &Simulation| {
        let p = sim.particles();
        let mut s: Vec<(u64, [u64; 6])> = (0..p.len())
            .map(|i| {
                (
                    p.id[i],
                    [
                        p.x[i].x.to_bits(),
                        p.x[i].y.to_bits(),
                        p.x[i].z.to_bits(),
                        p.v[i].x.to_bits(),
                        p.w[i].y.to_bits(),
                        p.f[i].z.to_bits(),
                    ],
                )
            })
            .collect();
        s.sort();
        s
    };
    let total = SORT_EVERY + 200;
    let pool = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
    };
    let straight = pool(1).install(|| {
        let (_, mut sim) = build();
        assert!(sim.particles().len() >= SORT_MIN_PARTICLES);
        if colloid {
            // the parallel sweep over several blocks is what the 2-thread run checks
            assert!(
                sim.particles().len() >= integrate::PARALLEL_THRESHOLD.max(4 * LUBRICATION_BLOCK)
            );
        }
        sim.step(total).unwrap();
        snapshot(&sim)
    });
    let resumed = pool(2).install(|| {
        let (cfg, mut sim) = build();
        sim.step(SORT_EVERY - 300).unwrap();
        let ckpt = sim.checkpoint();
        let mut again = Simulation::from_checkpoint(cfg.clone(), ckpt).unwrap();
        again.step(total - (SORT_EVERY - 300)).unwrap();
        snapshot(&again)
    });
    assert_eq!(straight.len(), resumed.len());
    assert!(
        straight == resumed,
        "restarted 2-thread run differs from the uninterrupted 1-thread run"
    );
}

/// Random insertion fills a periodic box to 30 % without any overlap, periodic images
/// included, reproducibly for a seed.
#[test]
fn random_insertion_in_periodic_box() {
    use colloidem_core::simulation::InsertionTarget;
    let mut cfg = config(0.6, vec![], 1e-10);
    cfg.domain = Domain::new(
        Vec3::zeros(),
        Vec3::new(50e-6, 50e-6, 50e-6),
        [true, true, true],
    )
    .unwrap();
    let place = |cfg: SimulationConfig| {
        let mut sim = Simulation::new(cfg).unwrap();
        let l = Vec3::new(50e-6, 50e-6, 50e-6);
        sim.insert_random(
            0,
            Vec3::zeros(),
            l,
            InsertionTarget::VolumeFraction(0.3),
            10_000_000,
        )
        .unwrap();
        sim.particles().x.clone()
    };
    let x = place(cfg.clone());
    let phi = x.len() as f64 * 4.0 / 3.0 * std::f64::consts::PI * A.powi(3) / (50e-6f64).powi(3);
    assert!((phi - 0.3).abs() < 0.001, "φ = {phi}");
    let d = cfg.domain;
    for i in 0..x.len() {
        for j in 0..i {
            assert!(
                d.minimum_image(x[j] - x[i]).norm() >= 2.0 * A,
                "{i} and {j} overlap"
            );
        }
    }
    assert_eq!(x, place(cfg.clone()));
    // in a flow, the inserted particles move with it (a feed enters with its flow)
    let mut flowing = cfg;
    flowing.flow = Some(colloidem_core::flow::Flow::Uniform {
        velocity: Vec3::new(4.5e-3, 0.0, -1e-3),
    });
    let mut sim = Simulation::new(flowing).unwrap();
    sim.insert_random(
        0,
        Vec3::zeros(),
        Vec3::new(50e-6, 50e-6, 50e-6),
        InsertionTarget::Count(20),
        10_000,
    )
    .unwrap();
    assert!(
        sim.particles()
            .v
            .iter()
            .all(|v| *v == Vec3::new(4.5e-3, 0.0, -1e-3))
    );
}

#[test]
fn contact_only_wall_has_no_colloid_law_and_delete_ids_removes_exactly_those() {
    use colloidem_core::interactions::InteractionSpec;
    let mut top = plane(0.6);
    top.name = "top".into();
    top.shape = WallShape::Plane {
        point: Vec3::new(0.0, 0.0, 40e-6),
        normal: Vec3::new(0.0, 0.0, -1.0),
    };
    top.contact_only = true;
    let mut cfg = config(0.6, vec![plane(0.6), top], 1e-10);
    cfg.interactions = Some(InteractionSpec {
        hamaker_pp: Some(1.4e-20),
        hamaker_pw: Some(0.6e-20),
        ..Default::default()
    });
    let mut sim = Simulation::new(cfg).unwrap();
    assert!(sim.wall_model(0, 0).colloid.is_some());
    assert!(sim.wall_model(0, 1).colloid.is_none());
    let x: Vec<Vec3> = (0..4)
        .map(|k| Vec3::new(-15e-6 + 10e-6 * k as f64, 0.0, 20e-6))
        .collect();
    let ids = sim.add_particles(0, &x, None).unwrap();
    assert_eq!(sim.delete_ids(&[ids[1], ids[3], 999]), 2);
    assert_eq!(sim.particles().id, vec![ids[0], ids[2]]);
}

/// The explicit damper (the study's treatment) follows the same squeeze-film solution at a
/// step below its bound m*/c, and a step above that bound is refused with the bound.
#[test]
fn explicit_lubrication_follows_squeeze_film_below_its_bound_and_refuses_above() {
    let d0 = 200e-9;
    let mut cfg = config(0.6, vec![plane(0.6)], 1.0);
    cfg.species[0].material.mechanical.density = 2000.0;
    cfg.lubrication = Some(LubricationSpec {
        min_gap: d0 / 25.0,
        range: Some(1e-6),
        explicit: true,
    });
    let g = 9.81e4;
    cfg.gravity = Vec3::new(0.0, 0.0, -g);
    let eta = cfg.medium.resolve().unwrap().viscosity;
    let rho_f = cfg.medium.resolve().unwrap().density;
    let volume = 4.0 / 3.0 * std::f64::consts::PI * A.powi(3);
    let (m, force) = (2000.0 * volume, (2000.0 - rho_f) * volume * g);
    // the stiffest damper is the one held at the minimum gap: m*/c there
    let bound = m / (6.0 * std::f64::consts::PI * eta * A * A / (d0 / 25.0));
    cfg.dt = 3.0 * bound;
    let err = Simulation::new(cfg.clone())
        .err()
        .expect("refused")
        .to_string();
    assert!(err.contains("Lubrication"), "{err}");
    let report = {
        let mut probe = cfg.clone();
        probe.dt = 1e-15;
        Simulation::new(probe)
            .unwrap()
            .suggest_timestep(0.01)
            .unwrap()
    };
    let lub = report.explicit_lubrication.unwrap();
    assert!((lub / bound - 1.0).abs() < 1e-9, "{lub:e} vs {bound:e}");
    assert!(err.contains(&format!("{:e}", report.stable)), "{err}");
    cfg.dt = 0.2 * bound;
    cfg.allow_unstable_dt = true; // above the contact bounds; no contact occurs
    let mut sim = Simulation::new(cfg).unwrap();
    sim.add_particles(0, &[Vec3::new(0.0, 0.0, A + d0)], None)
        .unwrap();
    let tau = 6.0 * std::f64::consts::PI * eta * A * A / force;
    for k in 1..=3 {
        sim.run_until(k as f64 * tau).unwrap();
        let gap = sim.particles().x[0].z - A;
        let expected = d0 * (-sim.time() / tau).exp();
        assert!(
            (gap / expected - 1.0).abs() < 0.02,
            "t = {:e}: gap {gap:e}, expected {expected:e}",
            sim.time()
        );
    }
}

/// Steps `sim` one step at a time for `steps` steps; returns the first step after which
/// particle 0 has a contact, and asserts that particle 1 never has one.
fn first_contact(sim: &mut Simulation, steps: u64) -> Option<u64> {
    let mut first = None;
    for n in 1..=steps {
        sim.step(1).unwrap();
        let counts = sim.contact_counts();
        assert_eq!(counts[1], 0, "the grazing sphere touched at step {n}");
        if first.is_none() && counts[0] > 0 {
            first = Some(n);
        }
    }
    first
}

/// The force loop skips the wall queries of particles out of reach of every wall (until
/// they have moved by their slack): a sphere launched at a plane wall from 5 skins away,
/// and one flying parallel to it just out of reach, must still touch it exactly when
/// free flight says — the first step with an overlap is the first whose end position
/// overlaps — and the grazing one never.
#[test]
fn wall_contact_starts_exactly_after_a_long_approach() {
    let dt = 1e-9;
    let mut cfg = config(0.6, vec![plane(0.6)], dt);
    cfg.skin = Some(0.1 * A);
    let mut sim = Simulation::new(cfg).unwrap();
    let (gap, speed) = (5.0 * 0.1 * A + 1e-10, 0.05);
    let (x0, z_graze) = (A + gap, A + 0.05 * A);
    sim.add_particles(
        0,
        &[Vec3::new(0.0, 0.0, x0), Vec3::new(-15e-6, 10e-6, z_graze)],
        Some(&[Vec3::new(0.0, 0.0, -speed), Vec3::new(1.0, 0.0, 0.0)]),
    )
    .unwrap();
    // free flight: z_n = x0 − n v dt; the first n with z_n < A (an overlap)
    let expected = (gap / (speed * dt)).floor() as u64 + 1;
    assert_eq!(first_contact(&mut sim, expected + 5), Some(expected));
}

/// The force loop queries only the walls each particle could reach at the last neighbour
/// build (and none for a particle out of reach of every wall): among six box obstacles a
/// sphere launched at the fourth from 5 skins away touches it exactly when free flight
/// says, and one flying over all six just out of reach never touches any.
#[test]
fn wall_contact_among_many_walls_starts_exactly_after_a_long_approach() {
    let dt = 1e-9;
    let top = 5e-6;
    let boxes = [-17.5e-6, -10.5e-6, -3.5e-6, 3.5e-6, 10.5e-6, 17.5e-6].map(|c| {
        let mut wall = plane(0.6);
        wall.shape = WallShape::SolidBox {
            lo: Vec3::new(c - 1.5e-6, -20e-6, 0.0),
            hi: Vec3::new(c + 1.5e-6, 20e-6, top),
        };
        wall
    });
    let mut cfg = config(0.6, boxes.to_vec(), dt);
    cfg.skin = Some(0.1 * A);
    let mut sim = Simulation::new(cfg).unwrap();
    let (gap, speed) = (5.0 * 0.1 * A + 1e-10, 0.05);
    sim.add_particles(
        0,
        &[
            Vec3::new(3.5e-6, 0.0, top + A + gap),
            Vec3::new(-19e-6, 10e-6, top + 1.05 * A),
        ],
        Some(&[Vec3::new(0.0, 0.0, -speed), Vec3::new(1.8, 0.0, 0.0)]),
    )
    .unwrap();
    let expected = (gap / (speed * dt)).floor() as u64 + 1;
    // from x = −19 µm past the last box's centre at 17.5 µm
    assert!(expected as f64 * dt * 1.8 > 36.5e-6);
    assert_eq!(first_contact(&mut sim, expected + 5), Some(expected));
}

/// The parallel pair loop — blocks of `forces::force_block` particles scattering their own
/// pairs, the pairs across blocks through their slots — leaves the state of the serial
/// loop bit for bit, on 2, 3 and 5 threads (blocks of 2560, 1792 and 1024 particles, the
/// last 5 blocks on 5 threads): a compressed
/// bed (every neighbour overlapping by 0.2 % of the diameter, random velocities and spins)
/// on a floor, with friction and rolling friction (springs across blocks) and, in the
/// second run, xDLVO and implicit lubrication (colloid forces and lubricated pairs across
/// blocks). Checks that there are contact pairs across blocks to get wrong.
#[test]
fn parallel_blocks_give_the_serial_state_for_any_thread_count() {
    for colloid in [false, true] {
        let one = blocks_run(1, colloid);
        for threads in [2, 3, 5] {
            let other = blocks_run(threads, colloid);
            assert_eq!(other.len(), one.len());
            let differ = one.iter().zip(&other).filter(|(a, b)| a != b).count();
            assert!(
                differ == 0,
                "{threads} threads, colloid {colloid}: {differ} particles differ from 1 thread"
            );
        }
    }
}

/// State bits (id, x, v, ω, F, T, contacts) after 150 steps of the bed of
/// [`parallel_blocks_give_the_serial_state_for_any_thread_count`] on `threads` threads.
fn blocks_run(threads: usize, colloid: bool) -> Vec<(u64, Vec<u64>)> {
    use colloidem_core::forces::{PARALLEL_THRESHOLD, force_block};
    use colloidem_core::neighbor::NeighborList;
    const SIDE: usize = 17;
    let s = 2.0 * A * 0.998;
    let l = SIDE as f64 * s;
    let mut cfg = config(0.9, vec![plane(0.9)], 1e-12);
    let mut ps = materials::get("aps").unwrap();
    ps.mechanical.young = 3.6e6;
    ps.mechanical.restitution = 0.9;
    ps.mechanical.friction = 0.5;
    ps.mechanical.rolling_friction = 0.1;
    cfg.species = vec![Species::hard("ps", 2.0 * A, ps).unwrap()];
    cfg.walls[0].material.mechanical.friction = 0.5;
    cfg.domain = Domain::new(Vec3::zeros(), Vec3::new(l, l, 2.0 * l), [true, true, false]).unwrap();
    cfg.gravity = Vec3::new(0.0, 0.0, -9.81e4);
    if colloid {
        add_colloid_forces(&mut cfg);
    }
    cfg.dt = Simulation::new(cfg.clone())
        .unwrap()
        .suggest_timestep(0.05)
        .unwrap()
        .suggested;
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| {
            let mut sim = Simulation::new(cfg).unwrap();
            let (mut x, mut v, mut w) = (Vec::new(), Vec::new(), Vec::new());
            let mut k = 0u64;
            // a Weyl sequence in [−1, 1): reproducible, no dependency
            let mut u = || {
                k += 1;
                2.0 * ((k as f64 * 0.618_033_988_749_895) % 1.0) - 1.0
            };
            for i in 0..SIDE {
                for j in 0..SIDE {
                    for m in 0..SIDE {
                        let c = Vec3::new(i as f64 + 0.5, j as f64 + 0.5, m as f64 + 0.5) * s;
                        x.push(c + Vec3::new(u(), u(), u().abs()) * 1e-4 * A);
                        v.push(Vec3::new(u(), u(), u()) * 1e-2);
                        w.push(Vec3::new(u(), u(), u()) * 1e-2 / A);
                    }
                }
            }
            sim.add_particles(0, &x, Some(&v)).unwrap();
            sim.set_angular_velocities(&w).unwrap();
            sim.step(150).unwrap();
            let p = sim.particles();
            let n = p.len();
            assert!(n >= PARALLEL_THRESHOLD);
            if threads == 1 {
                // the serial loop: one block
                return state_bits(&sim);
            }
            let block = force_block(n, threads);
            // contact pairs across blocks, in the engine's (Morton) order of the last step
            let mut lists = NeighborList::new(1e-3 * A).unwrap();
            lists
                .build(&sim.config().domain, &p.x, &p.radius, 0.0)
                .unwrap();
            let across = (0..n)
                .flat_map(|i| {
                    lists
                        .upper_neighbors(i)
                        .iter()
                        .map(move |&j| (i, j as usize))
                })
                .filter(|&(i, j)| {
                    let d = sim.config().domain.minimum_image(p.x[j] - p.x[i]);
                    i / block != j / block && d.norm() < p.radius[i] + p.radius[j]
                })
                .count();
            assert!(
                across > 500,
                "{across} contact pairs across blocks of {block}"
            );
            state_bits(&sim)
        })
}

/// Per particle (sorted by id): its id and the bits of x, v, ω, F, T and its contact count.
fn state_bits(sim: &Simulation) -> Vec<(u64, Vec<u64>)> {
    let p = sim.particles();
    let n = p.len();
    let contacts = sim.contact_counts();
    let mut state: Vec<(u64, Vec<u64>)> = (0..n)
        .map(|i| {
            let bits = [p.x[i], p.v[i], p.w[i], p.f[i], p.t[i]]
                .iter()
                .flat_map(|a| a.iter().map(|c| c.to_bits()).collect::<Vec<_>>())
                .chain([u64::from(contacts[i])])
                .collect();
            (p.id[i], bits)
        })
        .collect();
    state.sort();
    state
}

/// xDLVO (A_pp = 1.4e-20 J, A_pw = 0.6e-20 J, the other values the defaults) and implicit
/// lubrication (1 nm minimum gap) on `cfg`, its step allowed above the colloid-stiffness
/// bound (the tests that use it run a few hundred steps).
fn add_colloid_forces(cfg: &mut SimulationConfig) {
    cfg.interactions = Some(colloidem_core::interactions::InteractionSpec {
        hamaker_pp: Some(1.4e-20),
        hamaker_pw: Some(0.6e-20),
        ..Default::default()
    });
    cfg.lubrication = Some(LubricationSpec {
        explicit: false,
        min_gap: 1e-9,
        range: None,
    });
    cfg.allow_unstable_dt = true;
}
