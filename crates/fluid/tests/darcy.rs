//! Darcy flow through the clean membrane of SPEC §5 (R_M = 2.4e9 1/m over 15 µm, water
//! η = 1e-3 Pa s) driven by a constant transmembrane pressure of 10/100/300 mbar
//! (SPEC §6.3): the flux must be Δp/(η R_M).

mod common;

use colloidem_core::Vec3;
use colloidem_fluid::Grid;
use colloidem_fluid::solver::{Boundary, Face, FluidConfig, FluidSolver, PorousZone, Schedule};
use common::{MU, RHO};

const R_M: f64 = 2.4e9;
const THICKNESS: f64 = 15e-6;

/// A 60 µm long channel along x with the membrane between 21 and 36 µm (its faces not on
/// cell faces: h = 2.5 µm), pressure inlet at x-, outlet p = 0 at x+.
fn membrane_channel(tmp: Schedule, walls_y: bool, membrane: bool) -> FluidSolver {
    let cells = if walls_y { [24, 16, 1] } else { [24, 4, 4] };
    let grid = Grid::new(
        Vec3::zeros(),
        Vec3::new(60e-6, 10e-6, 10e-6),
        cells,
        [false, !walls_y, true],
    )
    .unwrap();
    let mut cfg = FluidConfig::new(grid, MU, RHO)
        .with_boundary(Boundary::PressureInlet {
            face: Face::XMinus,
            pressure: tmp,
        })
        .with_boundary(Boundary::PressureOutlet {
            face: Face::XPlus,
            pressure: 0.0,
        });
    if membrane {
        // laterally larger than the domain (clipped); 15 µm thick along the flow axis
        cfg = cfg.with_porous(PorousZone {
            lo: Vec3::new(21e-6, -1.0, -1.0),
            hi: Vec3::new(21e-6 + THICKNESS, 1.0, 1.0),
            resistance: R_M,
        });
    }
    FluidSolver::new(cfg, &[]).unwrap()
}

#[test]
fn clean_membrane_gives_the_darcy_flux_at_10_100_300_mbar() {
    for mbar in [10.0, 100.0, 300.0] {
        let dp = mbar * 100.0;
        // Laterally periodic channel: plug flow, no wall friction, so the channel's own
        // resistance is exactly zero and only the membrane resists.
        let mut s = membrane_channel(Schedule::constant(dp), false, true);
        let r = s.solve_steady(1e-12, 50).unwrap();
        // the fluid enters from rest at the total pressure Δp, so the membrane sees
        // Δp − ½ρu² (2.6e-6 of Δp at 300 mbar): ½ρu² + ηR u = Δp
        let (er, darcy) = (MU * R_M, dp / (MU * R_M));
        let flux = (-er + (er * er + 2.0 * RHO * dp).sqrt()) / RHO;
        assert!(flux < darcy && (flux / darcy - 1.0).abs() < 1e-5);
        let us = s.superficial_velocity();
        eprintln!(
            "{mbar:5} mbar: u_s = {us:.6e} m/s, Δp/(η R_M) = {flux:.6e}, error {:+.2e} ({r:?})",
            us / flux - 1.0
        );
        assert!((us / flux - 1.0).abs() < 1e-6, "{us} vs {flux}");
        assert!((s.pressure_drop() - dp).abs() < 1e-12 * dp);
        // Tolerance 1e-6 (the requirement is 1 %): the discrete Darcy sink integrates to
        // exactly ν R across the zone, so only the solver tolerances remain.
    }
}

#[test]
fn membrane_in_a_walled_channel_with_its_resistance_accounted_for() {
    // No-slip plates at y = 0 and 10 µm. The channel's own resistance R_ch is measured by
    // the same run without the membrane, in the Stokes regime where it is a constant
    // (Δp = 1 Pa, Re ≈ 1e-3; at 100 mbar the open channel would run at Re ≈ 14):
    // R_ch = Δp/(η u_s) ≈ 12 L/H² = 7.2e6 1/m, 0.3 % of R_M. The membrane run must then
    // give Δp/(η (R_M + R_ch)) within 1 %.
    let dp = 100.0 * 100.0;
    let mut open = membrane_channel(Schedule::constant(1.0), true, false);
    open.solve_steady(1e-12, 50).unwrap();
    let r_ch = 1.0 / (MU * open.superficial_velocity());
    assert!(
        (r_ch / (12.0 * 60e-6 / (10e-6f64).powi(2)) - 1.0).abs() < 0.02,
        "{r_ch}"
    );
    let mut s = membrane_channel(Schedule::constant(dp), true, true);
    s.solve_steady(1e-12, 50).unwrap();
    let want = dp / (MU * (R_M + r_ch));
    let us = s.superficial_velocity();
    eprintln!(
        "walled channel: R_ch = {r_ch:.4e} 1/m, u_s = {us:.6e}, expected {want:.6e}, error {:+.2e}",
        us / want - 1.0
    );
    assert!((us / want - 1.0).abs() < 0.01);
}

#[test]
fn transient_tmp_ramp_tracks_the_darcy_flux() {
    // SPEC §7 pressure steps, compressed in time: 10 → 300 mbar over 30 µs, then hold,
    // from the steady state at 10 mbar. The plug of fluid (length L = 60 µm) has the
    // lumped dynamics ρ L du/dt = Δp(t) − η R_M u (relaxation time τ = ρL/(ηR_M) = 25 ns);
    // with implicit Euler at Δt = 1 µs the flux lags Δp/(ηR_M) by τ/Δt ≈ 2.5 % of each
    // step's jump. The solver must follow that discrete lumped model within 0.1 % and the
    // quasi-steady Darcy flux within 1 % once the jumps per step are below 40 %.
    let tmp = Schedule::new(vec![0.0, 30e-6, 50e-6], vec![1000.0, 30000.0, 30000.0]).unwrap();
    let mut s = membrane_channel(tmp.clone(), false, true);
    s.solve_steady(1e-12, 50).unwrap();
    assert!((s.superficial_velocity() / (1000.0 / (MU * R_M)) - 1.0).abs() < 1e-6);
    let dt = 1e-6;
    let tau_dt = RHO * 60e-6 / (MU * R_M) / dt;
    let mut lumped = s.superficial_velocity();
    let mut t = 0.0;
    for step in 0..50 {
        let r = s.step(dt, t).unwrap();
        t += dt;
        let darcy = tmp.value(t) / (MU * R_M);
        lumped = (lumped * tau_dt + darcy) / (1.0 + tau_dt);
        let us = s.superficial_velocity();
        assert!(
            (us / lumped - 1.0).abs() < 1e-3,
            "step {step}: {us} vs lumped {lumped} ({r:?})"
        );
        if step >= 2 {
            assert!(
                (us / darcy - 1.0).abs() < 0.01,
                "step {step}: {us} vs {darcy}"
            );
        }
        // the Poisson solve stops at its default 1e-10 of its right-hand side, which the
        // TMP jump dominates: ~1e-8 of the throughflow
        assert!(r.relative_divergence < 1e-7, "{r:?}");
        assert!((s.pressure_drop() - tmp.value(t)).abs() < 1e-9 * tmp.value(t));
    }
}
