//! Tests of the coupling: the automatic interval, drag coefficients, the exchange field
//! and the held forces.

use super::*;
use crate::grid::Grid;
use crate::solver::{Face, Schedule};

fn config(inlet: Option<f64>) -> FluidConfig {
    let grid = Grid::new(
        Vec3::zeros(),
        Vec3::new(40e-6, 20e-6, 10e-6),
        [8, 4, 4],
        [false, true, true],
    )
    .unwrap();
    let cfg = FluidConfig::new(grid, 1e-3, 1000.0).with_boundary(Boundary::PressureOutlet {
        face: Face::XPlus,
        pressure: 0.0,
    });
    match inlet {
        Some(u) => cfg.with_boundary(Boundary::VelocityInlet {
            face: Face::XMinus,
            velocity: Schedule::new(vec![0.0, 1.0], vec![0.5 * u, -u]).unwrap(),
        }),
        None => cfg,
    }
}

/// h_min = 2.5 µm: viscous time ρh²/η = 6.25e-6 s, a tenth of it per fluid step is
/// 625 DEM steps of 1e-9 s; an inlet of 1 m/s (|−1| the largest knot) makes the
/// convective time h/U = 2.5e-6 s the shorter: 250 steps; never below 1.
#[test]
fn automatic_interval_from_the_time_scales() {
    assert_eq!(automatic_interval(&config(None), 1e-9), 625);
    assert_eq!(automatic_interval(&config(Some(1.0)), 1e-9), 250);
    assert_eq!(automatic_interval(&config(None), 1.0), 1);
    let cfg = config(None);
    let solver = FluidSolver::new(cfg, &[]).unwrap();
    let coupling = CouplingConfig {
        every: 0,
        drag: DragLaw::Stokes,
        voidage: VoidageMethod::Centre,
        min_voidage: 0.1,
        smoothing_length: None,
        smoothing_scheme: SmoothingScheme::Implicit,
        self_induced_correction: true,
        follow_inlet: None,
    };
    let c = CoupledFluid::new(solver, coupling, 1e-9, 1000.0).unwrap();
    assert_eq!(c.interval(), 625);
}

/// The drag law's β whatever the particle's drag relaxation time m/β against the DEM
/// step (the integrator applies the drag exactly; it once was capped at m/Δt).
#[test]
fn drag_coefficient_is_the_law_s_for_light_and_heavy_particles() {
    let solver = FluidSolver::new(config(None), &[]).unwrap();
    let coupling = CouplingConfig {
        every: 1,
        drag: DragLaw::Stokes,
        voidage: VoidageMethod::Centre,
        min_voidage: 0.1,
        smoothing_length: None,
        smoothing_scheme: SmoothingScheme::Implicit,
        self_induced_correction: false,
        follow_inlet: None,
    };
    let c = CoupledFluid::new(solver, coupling, 1e-6, 1000.0).unwrap();
    let (x, v, w, a) = (
        [Vec3::new(20e-6, 10e-6, 5e-6)],
        [Vec3::zeros()],
        [Vec3::zeros()],
        [1e-6],
    );
    let stokes = 6.0 * PI * 1e-3 * 1e-6;
    for (mass, expected) in [(1e-12, stokes), (1e-15, stokes)] {
        let view = CouplingView {
            x: &x,
            v: &v,
            w: &w,
            hydrodynamic_radius: &a,
            mass: &[mass],
            dt: 1e-6,
            viscosity: 1e-3,
            exact_drag: false,
        };
        let st = Stencil::new(c.solver.grid(), &x[0]);
        let beta = c.raw_coefficient(&view, 0, &st);
        assert!(
            (beta / expected - 1.0).abs() < 1e-12,
            "{beta:e} vs {expected:e}"
        );
    }
}

/// A channel from the origin to `hi` (m) in `cells`, velocity inlet of 1 mm/s at x−,
/// pressure outlet at x+, and a Stokes-drag, centre-voidage coupling every step.
fn stokes_channel(
    hi: Vec3,
    cells: [usize; 3],
    periodic: [bool; 3],
) -> (FluidConfig, CouplingConfig) {
    let grid = Grid::new(Vec3::zeros(), hi, cells, periodic).unwrap();
    let cfg = FluidConfig::new(grid, 1e-3, 1000.0)
        .with_boundary(Boundary::PressureOutlet {
            face: Face::XPlus,
            pressure: 0.0,
        })
        .with_boundary(Boundary::VelocityInlet {
            face: Face::XMinus,
            velocity: Schedule::new(vec![0.0], vec![1e-3]).unwrap(),
        });
    let coupling = CouplingConfig {
        every: 1,
        drag: DragLaw::Stokes,
        voidage: VoidageMethod::Centre,
        min_voidage: 0.1,
        smoothing_length: None,
        smoothing_scheme: SmoothingScheme::Implicit,
        self_induced_correction: false,
        follow_inlet: None,
    };
    (cfg, coupling)
}

/// The self-induced correction's K_raw, deposited and smoothed alone, is the exchange
/// field of the full deposit (K with β u_p in lockstep) bit for bit.
#[test]
fn raw_exchange_is_the_full_deposit_s_exchange_field() {
    let (cfg, mut coupling) = stokes_channel(
        Vec3::new(40e-6, 20e-6, 10e-6),
        [16, 8, 4],
        [false, true, true],
    );
    coupling.smoothing_length = Some(5e-6);
    let mut c =
        CoupledFluid::new(FluidSolver::new(cfg, &[]).unwrap(), coupling, 1e-9, 1000.0).unwrap();
    let x: Vec<Vec3> = (0..7)
        .map(|k| Vec3::new(3e-6 + 5.1e-6 * k as f64, 2e-6 + 2.3e-6 * k as f64, 7e-6))
        .collect();
    let v: Vec<Vec3> = (0..7)
        .map(|k| Vec3::new(1e-4, -2e-5 * k as f64, 3e-6))
        .collect();
    let (w, radius, m) = (vec![Vec3::zeros(); 7], vec![1e-6; 7], vec![4e-15; 7]);
    let view = CouplingView {
        x: &x,
        v: &v,
        w: &w,
        hydrodynamic_radius: &radius,
        mass: &m,
        dt: 1e-9,
        viscosity: 1e-3,
        exact_drag: false,
    };
    c.beta = (0..7).map(|k| 1e-8 * (1.0 + k as f64)).collect();
    c.deposit_raw_exchange(&view).unwrap();
    c.deposit_exchange(&view).unwrap();
    assert!(c.k_raw.iter().any(|&k| k > 0.0));
    let bits = |f: &[f64]| f.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&c.k_raw), bits(&c.exchange));
}

/// Between exchanges the held force follows the particle's velocity with the local
/// exchange and continuity (`Held::response`): F(v₀ + δ) − F(v₀) = −(β + R) δ,
/// R = β c + r (1 + c). Hand-checked case: one sphere (a = 2 µm, Stokes β = 6πηa) at
/// the centre of a 5 µm cell, so that its interpolation weights are that cell's
/// alone: K = β/V_cell and, by the centre method, ε = 1 − V_p/V_cell, so r = β
/// (V_p/V_cell)/ε = 0.366 β and c = φ/ε = r/β, hence β + R = β (1 + c)² = 1.866 β;
/// the same at a step where m/Δt is below it (no cap: the integrator applies the
/// damping part exactly). The force is reported as F₀ into `force` and γ = β + R
/// into `damping`. Tolerance 1e-12 (round-off).
#[test]
fn held_force_responds_to_the_velocity_with_the_local_exchange_and_continuity() {
    let (cfg, coupling) = stokes_channel(
        Vec3::new(20e-6, 10e-6, 10e-6),
        [4, 2, 2],
        [false, true, true],
    );
    let (a, rho) = (2e-6, 1000.0);
    let volume = 4.0 / 3.0 * PI * a * a * a;
    let mass = rho * volume;
    let beta = 6.0 * PI * 1e-3 * a;
    let cell = 125e-18;
    let c_phi = (volume / cell) / (1.0 - volume / cell);
    assert!((c_phi - 0.366).abs() < 1e-3);
    let gamma = beta * (1.0 + c_phi).powi(2);
    let x = [Vec3::new(7.5e-6, 2.5e-6, 2.5e-6)];
    let (w, radius, m) = ([Vec3::zeros()], [a], [mass]);
    for dt in [1e-9, mass / (1.2 * beta)] {
        let mut c = CoupledFluid::new(
            FluidSolver::new(cfg.clone(), &[]).unwrap(),
            coupling.clone(),
            dt,
            1000.0,
        )
        .unwrap();
        let v0 = [Vec3::new(1e-4, -2e-5, 3e-5)];
        let at_exchange = CouplingView {
            x: &x,
            v: &v0,
            w: &w,
            hydrodynamic_radius: &radius,
            mass: &m,
            dt,
            viscosity: 1e-3,
            exact_drag: false,
        };
        c.exchange(&at_exchange, 0.0).unwrap();
        let force = |c: &mut CoupledFluid, v: Vec3| {
            let (v, mut f, mut t, mut g) =
                ([v], vec![Vec3::zeros()], vec![Vec3::zeros()], vec![0.0]);
            c.add_forces(
                &CouplingView {
                    v: &v,
                    ..at_exchange
                },
                &mut f,
                &mut t,
                &mut g,
            );
            assert!((g[0] / gamma - 1.0).abs() < 1e-12, "γ = {:e}", g[0]);
            f[0] - g[0] * v[0]
        };
        let v0 = v0[0];
        let delta = Vec3::new(-3e-4, 1e-4, 2e-4);
        let change = force(&mut c, v0 + delta) - force(&mut c, v0);
        let want = -gamma * delta;
        assert!(
            (change - want).norm() < 1e-12 * want.norm(),
            "dt = {dt:e}: {change:?} vs {want:?}"
        );
    }
}

/// Between exchanges a particle keeps the drag held for it while it stays within
/// reach of where it was; beyond, or after insertion/deletion, it gets the drag at its
/// current position, which is then held for it in turn; a reordering carries the held
/// drag with the particles. The field varies along z (no-slip walls), so the drags
/// at different heights differ.
#[test]
fn held_drag_follows_the_particle_only_within_reach() {
    let (cfg, coupling) = stokes_channel(
        Vec3::new(40e-6, 20e-6, 10e-6),
        [8, 4, 4],
        [false, true, false],
    );
    let mut c =
        CoupledFluid::new(FluidSolver::new(cfg, &[]).unwrap(), coupling, 1e-6, 1000.0).unwrap();
    let mut x = vec![Vec3::new(20e-6, 10e-6, 2e-6), Vec3::new(12e-6, 8e-6, 3e-6)];
    let v = [Vec3::zeros(); 2];
    /// Two particles at `x` with velocities `v` (spin, radii and masses in `rest`).
    fn view_of<'a>(
        x: &'a [Vec3],
        v: &'a [Vec3],
        rest: &'a ([Vec3; 2], [f64; 2], [f64; 2]),
    ) -> CouplingView<'a> {
        CouplingView {
            x,
            v,
            w: &rest.0,
            hydrodynamic_radius: &rest.1,
            mass: &rest.2,
            dt: 1e-6,
            viscosity: 1e-3,
            exact_drag: false,
        }
    }
    let rest = ([Vec3::zeros(); 2], [1e-6; 2], [1e-12; 2]);
    // the force at the particles' velocities v: F₀ − γ v
    let view = |c: &mut CoupledFluid, x: &[Vec3]| -> [Vec3; 2] {
        let (mut f, mut t, mut g) = (vec![Vec3::zeros(); 2], vec![Vec3::zeros(); 2], vec![0.0; 2]);
        c.add_forces(&view_of(x, &v, &rest), &mut f, &mut t, &mut g);
        [f[0] - g[0] * v[0], f[1] - g[1] * v[1]]
    };
    c.exchange(&view_of(&x, &v, &rest), 0.0).unwrap();
    let at_exchange = view(&mut c, &x);
    let b = c.last_balance().unwrap();
    // the forces of the exchange step are the ones balanced (summed in another order)
    let total = b.drag + b.pressure_force;
    assert!((at_exchange[0] + at_exchange[1] - total).norm() < 1e-14 * total.norm());
    let reach = HELD_REACH * 2.5e-6;
    x[0].z += 0.5 * reach;
    x[1].z += 0.5e-6;
    let moved = view(&mut c, &x);
    assert_eq!(moved[0], at_exchange[0]);
    assert!((moved[1] - at_exchange[1]).norm() > 1e-3 * at_exchange[1].norm());
    let fresh = |c: &CoupledFluid, x: &[Vec3], i: usize| {
        let h = c.held_at(&view_of(x, &v, &rest), i, v[i]);
        let (f0, gamma) = h.linear();
        f0 - gamma * v[i]
    };
    assert_eq!(moved[1], fresh(&c, &x, 1));
    // held anew where it went: within reach of there it keeps that drag
    let there = x[1];
    x[1].z += 0.5 * reach;
    assert_eq!(view(&mut c, &x)[1], moved[1]);
    assert_ne!(fresh(&c, &x, 1), moved[1]);
    x[1] = there;
    // reordered, the held drags go with their particles
    c.particles_reordered(&[1, 0]);
    let swapped = [x[1], x[0]];
    assert_eq!(view(&mut c, &swapped), [moved[1], moved[0]]);
    c.particles_changed();
    assert_eq!(view(&mut c, &x)[0], fresh(&c, &x, 0));
    assert_ne!(view(&mut c, &x)[0], at_exchange[0]);
}
