//! Two-way coupled settling through the whole engine (DEM `Simulation` + `CoupledFluid`):
//! a single sphere against Stokes' terminal velocity, hindered settling of suspensions
//! against Richardson–Zaki, and the momentum balance of the exchange.
//!
//! The boxes are fully periodic. The fluid carries the uniform body force −ΣW/V_f that
//! balances the particles' buoyant weights W (the mean pressure gradient of a column), so
//! the mixture's momentum stays zero and a steady state exists.

mod coupled;

use colloidem_core::Vec3;
use colloidem_fluid::drag::DragLaw;
use colloidem_fluid::smoothing::SmoothingScheme;
use coupled::{Case, hasimoto_factor, settle};

/// A single sphere (d = 10 µm, ρ_p = 10⁴ kg/m³, Re ≈ 5e-3) in a periodic box of
/// 16³ cells, at a generic position inside its cell, the fluid stepping every 20 DEM
/// steps. Expected: Stokes' U = W/(3πηd) times Hasimoto's periodic-array factor
/// 1 − 1.7601 φ^{1/3} + φ (J. Fluid Mech. 5, 317 (1959); 0.911 at L = 16 d, 0.963 at
/// L = 38 d) — the images are resolved by the grid, not a numerical error. Tolerance 5 %
/// (the bound); the uncorrected coupling must miss it (≥ 10 % fast), so the
/// test fails if the correction does nothing.
#[test]
fn single_sphere_reaches_stokes_terminal_velocity() {
    let d = 10e-6;
    for (cell_over_d, smoothing, scheme, every) in [
        (1.0, Some(1.0), SmoothingScheme::Implicit, 20),
        (1.0, Some(1.0), SmoothingScheme::Explicit, 20),
        (2.4, None, SmoothingScheme::Implicit, 20),
    ] {
        let h = cell_over_d * d;
        let mut results = Vec::new();
        for correction in [true, false] {
            let case = Case {
                d,
                cells: 16,
                h,
                positions: vec![Vec3::new(7.3 * h, 8.7 * h, 8.45 * h)],
                drag: DragLaw::Stokes,
                smoothing_length: smoothing.map(|s| s * h),
                smoothing_scheme: scheme,
                correction,
                every,
            };
            let out = settle(&case, h); // one cell: the mobility is periodic in the cell
            let expected = out.stokes * hasimoto_factor(out.volume_fraction);
            let ratio = out.velocity / expected;
            eprintln!(
                "h = {cell_over_d} d, smoothing {smoothing:?} h ({scheme:?}), correction {correction}: U = {:.4e} m/s, \
                 U/U_expected = {ratio:.4} (Hasimoto factor {:.4})",
                out.velocity,
                hasimoto_factor(out.volume_fraction)
            );
            results.push(ratio);
        }
        assert!(
            (results[0] - 1.0).abs() < 0.05,
            "h = {cell_over_d} d: corrected settling velocity {:.4} of the expected",
            results[0]
        );
        assert!(
            results[1] > 1.1,
            "h = {cell_over_d} d: the uncorrected coupling should settle ≥ 10 % too fast, got {:.4}",
            results[1]
        );
    }
}

/// Hindered settling of a random suspension (d = 10 µm, cells of 3 d, smoothing over one
/// cell, Gidaspow drag) against Richardson & Zaki (1954): U/U_t = ε^n, n = 4.65 at
/// Re_t < 0.2 (here 5e-3; the box is periodic, so no wall term 19.5 d/D). The mean-field
/// model (Wen–Yu's ε^−2.65 at the interstitial slip, the column's pressure gradient
/// carrying φ of the weight) gives ε^4.65 exactly; the test measures what the coupling
/// (voidage fluctuations, screening, interpolation, the self-induced correction) does to
/// it. Tolerance 15 % (the bound). Returns U/U_t for each φ.
fn hindered(fractions: &[f64], cells: usize) -> Vec<f64> {
    let d = 10e-6;
    let h = 3.0 * d;
    fractions
        .iter()
        .map(|&phi| {
            let case = Case {
                d,
                cells,
                h,
                positions: vec![],
                drag: DragLaw::Gidaspow,
                smoothing_length: Some(h),
                smoothing_scheme: SmoothingScheme::Implicit,
                correction: true,
                every: 10,
            };
            let out = coupled::settle_filled(&case, phi, 0.3 * h);
            let eps = 1.0 - out.volume_fraction;
            let rz = eps.powf(4.65);
            let ratio = out.velocity / out.stokes;
            eprintln!(
                "φ = {:.4}: U/U_t = {ratio:.4}, Richardson–Zaki ε^4.65 = {rz:.4} ({:+.1} %)",
                out.volume_fraction,
                100.0 * (ratio / rz - 1.0)
            );
            assert!(
                (ratio / rz - 1.0).abs() < 0.15,
                "φ = {phi}: U/U_t = {ratio:.4} against ε^4.65 = {rz:.4}"
            );
            ratio
        })
        .collect()
}

/// The quick variant of the suite: φ = 0.1 in a box of 6³ cells (18 d).
#[test]
fn hindered_settling_follows_richardson_zaki() {
    hindered(&[0.1], 6);
}

/// φ = 0.05, 0.1, 0.15, 0.2 in a box of 8³ cells (24 d); several minutes in release:
/// `cargo test --release -p colloidem-fluid --test settling -- --ignored`.
#[test]
#[ignore]
fn hindered_settling_sweep() {
    let u = hindered(&[0.05, 0.1, 0.15, 0.2], 8);
    assert!(u.windows(2).all(|w| w[1] < w[0]), "{u:?}");
}

/// Momentum balance through the engine: at an exchange step the drag the particles get
/// equals the exchange the fluid received, Σ β_i (u_i − v_i) = Σ_c K_c V_c (u_c − ⟨u_p⟩_c),
/// and the forces the DEM integrates, Σ (f_i − γ_i v_i), are exactly weight + drag +
/// pressure-gradient force (contacts cancel pairwise). Tolerance: 1e-12 of the drag (round-off of sums over ~10³
/// particles and cells), with and without smoothing (both schemes): the smoothing is a fixed
/// polynomial of a symmetric operator, so it is symmetric to round-off.
#[test]
fn exchange_balances_the_drag_on_the_particles() {
    let d = 10e-6;
    let h = 3.0 * d;
    for (smoothing, scheme) in [
        (None, SmoothingScheme::Implicit),
        (Some(h), SmoothingScheme::Implicit),
        (Some(h), SmoothingScheme::Explicit),
    ] {
        let tol = 1e-12;
        let case = Case {
            d,
            cells: 6,
            h,
            positions: vec![],
            drag: DragLaw::DiFelice,
            smoothing_length: smoothing,
            smoothing_scheme: scheme,
            correction: true,
            every: 1,
        };
        let (mut sim, _) = coupled::build(&case, 0.1);
        sim.step(40).unwrap();
        let b = sim.fluid().and_then(|f| f.last_balance()).unwrap();
        let scale = b.drag.norm();
        assert!(scale > 0.0);
        assert!(
            (b.exchange - b.drag).norm() <= tol * scale,
            "smoothing {smoothing:?} ({scheme:?}): exchange {:?} drag {:?}",
            b.exchange,
            b.drag
        );
        let p = sim.particles();
        let g = sim.config().gravity;
        let rho_f = sim.water().density;
        let weight: Vec3 = (0..p.len())
            .map(|i| {
                (p.mass[i] - rho_f * 4.0 / 3.0 * std::f64::consts::PI * p.radius[i].powi(3)) * g
            })
            .sum();
        // The DEM integrates f − γ v (the drag's linear part as damping γ) at the velocity
        // v½ of the force evaluation, before the step's last half kick, which took it to
        // v = v½ e^{−x} + f (h/m) φ(x), x = γh/m, h = dt/2 (colloidem_core::integrate);
        // inverted here (x ≪ 1 in this suspension, so the inversion is well conditioned).
        let h = 0.5 * sim.config().dt;
        let total: Vec3 = (0..p.len())
            .map(|i| {
                let x = p.damping[i] * h / p.mass[i];
                let phi = if x > 0.0 { -(-x).exp_m1() / x } else { 1.0 };
                let v_half = (p.v[i] - p.f[i] * (h / p.mass[i] * phi)) / (-x).exp();
                p.f[i] - p.damping[i] * v_half
            })
            .sum();
        let expected = weight + b.drag + b.pressure_force;
        assert!(
            (total - expected).norm() <= 1e-10 * weight.norm(),
            "Σ F = {total:?}, weight + drag + pressure = {expected:?}"
        );
    }
}

/// A fluid replaced by the next stage's (as a protocol stage setting its inlet does)
/// keeps its exchanges in the simulation's timings: after 4 exchanges of the first fluid
/// and 3 of the second, the breakdown counts 7 and its solve time does not go back, so
/// the overhead over a run (exchange − solve + forces, over the pairs) stays that of the
/// whole run. Exact counts: each step with `every = 1` exchanges once.
#[test]
fn timings_keep_the_exchanges_of_a_replaced_fluid() {
    let d = 10e-6;
    let case = Case {
        d,
        cells: 4,
        h: 3.0 * d,
        positions: vec![],
        drag: DragLaw::DiFelice,
        smoothing_length: None,
        smoothing_scheme: SmoothingScheme::Implicit,
        correction: false,
        every: 1,
    };
    let (mut sim, _) = coupled::build(&case, 0.05);
    sim.step(4).unwrap();
    let first = sim.timings().coupling.unwrap();
    assert_eq!(first.exchanges, 4);
    let (eta, rho_f, dt) = (sim.water().viscosity, sim.water().density, sim.config().dt);
    sim.set_fluid(Box::new(coupled::fluid(&case, 0.0, eta, rho_f, dt)));
    assert_eq!(sim.timings().coupling.unwrap().exchanges, 4);
    sim.step(3).unwrap();
    let t = sim.timings();
    let both = t.coupling.unwrap();
    assert_eq!(both.exchanges, 7);
    assert!(both.fluid_solve > first.fluid_solve);
    assert!(t.exchange >= both.fluid_solve + both.voidage + both.drag);
}
