//! A coupled run restarted from its checkpoint continues bit-identically: the fluid's
//! state (velocities, pressure, the pressure increment that warm-starts the next solve,
//! the voidage history) and the coupling's held fields travel with the checkpoint.

mod coupled;

use colloidem_core::simulation::Simulation;
use colloidem_fluid::drag::DragLaw;
use colloidem_fluid::smoothing::SmoothingScheme;
use coupled::{Case, body_force, build, fluid, on_threads};

/// Spheres of 10 µm in a periodic box of 6³ cells of 3 d, smoothing over a cell, the
/// self-induced correction on, the fluid every `every` DEM steps.
fn suspension(drag: DragLaw, every: u64) -> Case {
    let d = 10e-6;
    Case {
        d,
        cells: 6,
        h: 3.0 * d,
        positions: vec![],
        drag,
        smoothing_length: Some(3.0 * d),
        smoothing_scheme: SmoothingScheme::Implicit,
        correction: true,
        every,
    }
}

#[test]
fn coupled_restart_continues_the_same_trajectory() {
    let case = suspension(DragLaw::Gidaspow, 7);
    let (mut straight, _) = build(&case, 0.05);
    straight.step(120).unwrap();

    let (mut first, _) = build(&case, 0.05);
    first.step(45).unwrap(); // mid-interval: the next exchange is at step 49
    let checkpoint = first.checkpoint();
    let state = checkpoint
        .fluid
        .clone()
        .expect("the fluid's state is checkpointed");
    let config = first.config().clone();
    let (eta, rho_f) = (first.water().viscosity, first.water().density);
    let n = checkpoint.particles.len() as f64;
    let mut resumed = Simulation::from_checkpoint(config.clone(), checkpoint).unwrap();
    let f = body_force(&case, n, rho_f);
    resumed
        .restore_fluid(Box::new(fluid(&case, f, eta, rho_f, config.dt)), &state)
        .unwrap();
    resumed.step(75).unwrap();

    let (a, b) = (straight.particles(), resumed.particles());
    assert_eq!(a.id, b.id);
    assert_eq!(a.x, b.x);
    assert_eq!(a.v, b.v);
    let (fa, fb) = (
        straight.fluid().and_then(|f| f.fields()).unwrap(),
        resumed.fluid().and_then(|f| f.fields()).unwrap(),
    );
    assert_eq!(fa.velocity, fb.velocity);
    assert_eq!(fa.pressure, fb.pressure);

    // a state of another grid is refused, naming the array
    let other = Case { cells: 5, ..case };
    let mut wrong = fluid(&other, f, eta, rho_f, config.dt);
    let err = colloidem_core::flow::FluidCoupling::restore(&mut wrong, &state).unwrap_err();
    assert!(
        err.to_string().contains("checkpoint.fluid.solver.u0"),
        "{err}"
    );
}

/// The coupled run is bit-identical on 1 and 2 threads (the per-particle loops are
/// parallel, the sums over particles and cells are in fixed order): ~1.1k spheres of
/// 10 µm, and ~9k of 5 µm in 12³ cells, enough for the held forces' parallel passes
/// (from 8192 particles).
#[test]
fn coupled_run_is_identical_for_any_thread_count() {
    let large = Case {
        d: 5e-6,
        cells: 12,
        h: 15e-6,
        ..suspension(DragLaw::Gidaspow, 5)
    };
    for (case, least) in [(suspension(DragLaw::DiFelice, 5), 500), (large, 8192)] {
        let run = |threads: usize| {
            on_threads(threads, || {
                let (mut sim, _) = build(&case, 0.1);
                sim.step(60).unwrap();
                let p = sim.particles();
                let mut state: Vec<(u64, [f64; 6])> = (0..p.len())
                    .map(|i| {
                        (
                            p.id[i],
                            [p.x[i].x, p.x[i].y, p.x[i].z, p.v[i].x, p.v[i].y, p.v[i].z],
                        )
                    })
                    .collect();
                state.sort_by_key(|s| s.0);
                let fields = sim.fluid().and_then(|f| f.fields()).unwrap();
                (state, fields.pressure.to_vec())
            })
        };
        let (a, pa) = run(1);
        let (b, pb) = run(2);
        assert!(a.len() > least, "{} particles", a.len());
        assert_eq!(a, b);
        assert_eq!(pa, pb);
    }
}
