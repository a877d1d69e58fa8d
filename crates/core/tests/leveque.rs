//! Convective–diffusive deposition onto the walls of a plane channel (issue 27): the
//! local Sherwood number of Brownian trajectories against the Lévêque solution.

use colloidem_core::analysis::channel::{ChannelDeposition, deposit_in_channel, sherwood};

/// 20 nm particles in water, H = 20 µm, ū = 5 mm/s (S = 1500 /s, Pe = ūH/D ≈ 9000),
/// both plates perfect sinks, Sh(x) in four bins over 20–100 µm. There the boundary
/// layer δ = (9Dx/S)^{1/3} is 1.1–1.9 µm, 5–9 % of H (the parabolic profile's curvature
/// changes the wall flux by about δ/2H), 55–95 times a_p (the sink at the centre height
/// a_p adds a slip of order a_p/δ) and 30–50 times the diffusive step √(2DΔt) (the
/// monitoring shift corrects the discrete check). About 1000 deposits per bin: a
/// standard error of 3 %, so 10 % is 3 errors, with the model errors above within it.
/// Measured: 0.99, 1.01, 0.99 and 0.92 of Lévêque (the last 2.3 errors low, as the
/// curvature predicts). Seen failing with the release uniform in z instead of ∝ u(z)
/// (the slow near-wall streamlines over-represented against the flux the normalisation
/// assumes): 3.8× Lévêque at 30 µm.
#[test]
fn sherwood_number_matches_leveque() {
    let setup = ChannelDeposition {
        height: 20e-6,
        length: 100e-6,
        mean_velocity: 5e-3,
        particle_radius: 20e-9,
        particle_density: 1050.0,
        viscosity: 1e-3,
        temperature: 298.15,
        released: 300_000,
        dt: 5e-5,
        max_time: 2.0,
        seed: 7,
    };
    let count = deposit_in_channel(&setup).unwrap();
    assert_eq!(count.remaining, 0, "{count:?}");
    let edges = [20e-6, 40e-6, 60e-6, 80e-6, 100e-6];
    for (x, sh, se) in sherwood(&setup, &count, &edges) {
        let leveque = setup.leveque_sherwood(x);
        eprintln!(
            "x = {:.0} µm: Sh {sh:.3} ± {se:.3}, Lévêque {leveque:.3}, ratio {:.3}",
            x * 1e6,
            sh / leveque
        );
        assert!(
            (sh / leveque - 1.0).abs() < 0.10,
            "x = {x:e} m: Sh {sh} ± {se}, Lévêque {leveque}"
        );
    }
}
