//! The explicit convection's stability bound (solver module docs, "Convection"): a step
//! longer than ν/|u|² is split into substeps, so a fast flow at the coupling's interval
//! (the backwash's 450 mm/s through the pore) stays stable and accurate.

use std::f64::consts::PI;

use colloidem_core::Vec3;
use colloidem_core::walls::{Wall, WallShape};
use colloidem_fluid::Grid;
use colloidem_fluid::solver::{Boundary, Face, FluidConfig, FluidSolver, Schedule};

/// Water, Pa s and kg/m³.
const MU: f64 = 1e-3;
const RHO: f64 = 1000.0;
/// Box side (m), cells per side and velocity amplitude (m/s): Re = U L/ν = 1000.
const L: f64 = 1e-3;
const N: usize = 32;
const U: f64 = 1.0;
/// Amplitude of the seeded grid mode, m/s.
const SEED: f64 = 1e-3 * U;

/// A periodic square (one periodic cell in z) holding the Taylor–Green vortex
/// u = U sin(kx) cos(ky), v = −U cos(kx) sin(ky), k = 2π/L, on the staggered faces,
/// with a divergence-free seed of the least stable grid mode, δ cos(8ky) in u and
/// δ cos(8kx) in v (wavelength 4 cells), δ = 1e-3 U: a step beyond the bound grows it
/// by about 14 % per step.
fn taylor_green() -> FluidSolver {
    let h = L / N as f64;
    let grid = Grid::new(
        Vec3::zeros(),
        Vec3::new(L, L, h),
        [N, N, 1],
        [true, true, true],
    )
    .unwrap();
    let mut s = FluidSolver::new(FluidConfig::new(grid, MU, RHO), &[]).unwrap();
    let k = 2.0 * PI / L;
    let field = |a: usize| -> Vec<f64> {
        let d = s.face_dims(a);
        let mut u = vec![0.0; d[0] * d[1] * d[2]];
        for i in 0..d[0] {
            for j in 0..d[1] {
                for l in 0..d[2] {
                    // face a sits on the cell boundary along a, at the centre across
                    let x = (i as f64 + if a == 0 { 0.0 } else { 0.5 }) * h;
                    let y = (j as f64 + if a == 1 { 0.0 } else { 0.5 }) * h;
                    u[(i * d[1] + j) * d[2] + l] = match a {
                        0 => U * (k * x).sin() * (k * y).cos() + SEED * (8.0 * k * y).cos(),
                        1 => -U * (k * x).cos() * (k * y).sin() + SEED * (8.0 * k * x).cos(),
                        _ => 0.0,
                    };
                }
            }
        }
        u
    };
    let (u, v, w) = (field(0), field(1), field(2));
    s.set_state([&u, &v, &w], &vec![0.0; N * N]).unwrap();
    s
}

/// Kinetic energy per unit mass summed over the cells, m²/s² (the vortex's decays as
/// e^{−4νk²t}).
fn energy(s: &FluidSolver) -> f64 {
    s.cell_velocity().iter().map(|u| u.norm_squared()).sum()
}

#[test]
fn steps_beyond_the_convective_bound_are_substepped_and_follow_the_viscous_decay() {
    let nu = MU / RHO;
    let mut s = taylor_green();
    let e0 = energy(&s);
    let bound = s.convective_time_step();
    // the cells' |u|² peak at U² (u and v peak in different cells; the faces sample
    // sin(kx) at kh/2 = 0.1 off its crest)
    assert!((bound / (nu / (U * U)) - 1.0).abs() < 0.02, "{bound:e}");
    // 20× the bound, 10× the von Neumann limit 2ν/|u|² of a single explicit step
    // (taken whole, such steps grow the seeded mode ×1e8 over the run and blow up)
    let dt = 20.0 * bound;
    let steps = 150;
    let mut t = 0.0;
    for n in 0..steps {
        let r = s.step(dt, t).unwrap();
        // the bound grows as the vortex decays (U² falls to 0.6 U² by the end)
        let expected = if n == 0 { 20..=21 } else { 10..=21 };
        assert!(expected.contains(&r.substeps), "step {n}: {r:?}");
        t += dt;
    }
    let k = 2.0 * PI / L;
    let exact = (-4.0 * nu * k * k * t).exp();
    let got = energy(&s) / e0;
    // Tolerance 1 %: the decay over t is e^{-0.47}; the discrete Laplacian's k² is low
    // by (kh)²/12 = 0.3 %, which at this decay shifts the energy by 0.15 %; the implicit
    // Euler's first-order error at νk²Δt_sub ≈ 1e-4 adds about as much.
    assert!(
        (got / exact - 1.0).abs() < 0.01,
        "energy ratio {got} against e^(-4νk²t) = {exact}"
    );
}

#[test]
fn a_step_is_the_same_as_its_substeps_taken_by_hand() {
    let mut whole = taylor_green();
    let mut parts = taylor_green();
    let dt = 5.0 * whole.convective_time_step();
    let r = whole.step(dt, 0.0).unwrap();
    assert_eq!(r.substeps, 5);
    let h = dt / 5.0;
    for k in 0..5 {
        let r = parts.step(h, k as f64 * h).unwrap();
        assert_eq!(r.substeps, 1);
    }
    for a in 0..3 {
        assert_eq!(whole.face_velocity(a), parts.face_velocity(a));
    }
    assert_eq!(whole.pressure(), parts.pressure());
}

#[test]
fn a_step_more_than_a_thousand_times_the_bound_is_refused_and_keeps_the_state() {
    let mut s = taylor_green();
    let before = s.face_velocity(0).to_vec();
    let dt = 2000.0 * s.convective_time_step();
    let e = s.step(dt, 0.0).unwrap_err().to_string();
    assert!(
        e.contains("fluid step at t = 0e0 s") && e.contains("stability bound"),
        "{e}"
    );
    assert_eq!(s.face_velocity(0), &before[..]);
    assert_eq!(s.time(), 0.0);
}

/// Cells of 5 µm, `cells` of them, periodic along the axes `periodic`, with the flow
/// reversed at `speed` (m/s): the velocity inlet at x− draws the fluid out, so it enters
/// through the pressure outlet (p = 0) at x+, as in a backwash.
fn reversed(cells: [usize; 3], periodic: [bool; 3], speed: f64) -> FluidConfig {
    let n = cells.map(|c| c as f64 * 5e-6);
    let grid = Grid::new(Vec3::zeros(), Vec3::new(n[0], n[1], n[2]), cells, periodic).unwrap();
    FluidConfig::new(grid, MU, RHO)
        .with_boundary(Boundary::VelocityInlet {
            face: Face::XMinus,
            velocity: Schedule::constant(-speed),
        })
        .with_boundary(Boundary::PressureOutlet {
            face: Face::XPlus,
            pressure: 0.0,
        })
}

/// A plug flow of `speed` (m/s) through a box periodic across, [`reversed`].
fn reversed_plug(speed: f64) -> FluidSolver {
    FluidSolver::new(reversed([20, 2, 1], [false, true, true], speed), &[]).unwrap()
}

#[test]
fn fluid_entering_through_a_pressure_face_comes_from_rest_at_its_total_pressure() {
    // Bernoulli from the reservoir at rest: the static pressure of the plug is −½ρU²
    let speed = 0.45;
    let mut s = reversed_plug(speed);
    let mut t = 0.0;
    for _ in 0..200 {
        s.step(2e-6, t).unwrap();
        t += 2e-6;
    }
    let expected = -0.5 * RHO * speed * speed;
    for (c, p) in s.pressure().iter().enumerate() {
        assert!(
            (p / expected - 1.0).abs() < 1e-6,
            "cell {c}: p = {p} Pa, expected {expected}"
        );
    }
    let u = s.cell_velocity();
    assert!(
        u.iter().all(|v| (v.x + speed).abs() < 1e-9 * speed),
        "{:?}",
        u[0]
    );
}

#[test]
fn a_backwash_jet_through_a_slot_next_to_the_pressure_face_stays_bounded() {
    // the study-2 backwash in two dimensions: 5 µm cells, a 10 µm slot 100 µm long,
    // 10 µm from the pressure face the fluid enters by, 450 mm/s over the 50 µm inlet
    // (2.25 m/s through the slot, Re = 22 on the slot), at the coupling's 2 µs interval
    let h = 5e-6;
    let block = |name: &str, y0: f64, y1: f64| {
        Wall::new(
            name,
            WallShape::SolidBox {
                lo: Vec3::new(8.0 * h, y0, -1.0),
                hi: Vec3::new(28.0 * h, y1, 1.0),
            },
        )
        .unwrap()
    };
    let walls = [block("below", -1.0, 4.0 * h), block("above", 6.0 * h, 1.0)];
    let speed = 0.45;
    let cfg = reversed([30, 10, 1], [false, false, true], speed);
    let mut s = FluidSolver::new(cfg, &walls).unwrap();
    let slot = speed * 5.0;
    let (dt, mut t) = (2e-6, 0.0);
    let (mut peak, mut substeps) = (0.0_f64, 0);
    for n in 0..1000 {
        let r = match s.step(dt, t) {
            Ok(r) => r,
            Err(e) => panic!("step {n}: {e}"),
        };
        substeps += r.substeps;
        t += dt;
        peak = s
            .cell_velocity()
            .iter()
            .map(|v| v.norm())
            .fold(peak, f64::max);
    }
    // the jet leaves the slot at about its mean velocity (two cells across: 1.125 × the
    // mean at the cell centres of the developed profile); a growing mode passes 2×
    assert!(
        peak < 2.0 * slot,
        "peak {peak} m/s against the slot's mean {slot} m/s"
    );
    assert!(
        (s.superficial_velocity() + speed).abs() < 1e-9,
        "{}",
        s.superficial_velocity()
    );
    // ν/|u|² at 2.25 m/s is 0.2 µs: the 2 µs steps are split
    assert!(substeps > 5000, "{substeps} substeps in 1000 steps");
}
