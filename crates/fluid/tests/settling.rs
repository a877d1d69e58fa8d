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
    for (cell_over_d, smoothing, every) in [(1.0, Some(1.0), 20), (2.4, None, 20)] {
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
                correction,
                every,
            };
            let out = settle(&case, h); // one cell: the mobility is periodic in the cell
            let expected = out.stokes * hasimoto_factor(out.volume_fraction);
            let ratio = out.velocity / expected;
            eprintln!(
                "h = {cell_over_d} d, smoothing {smoothing:?} h, correction {correction}: U = {:.4e} m/s, \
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
