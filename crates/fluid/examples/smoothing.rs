//! Repeated conservative smoothings on study 1's chip grid with square pillars, for
//! instruction counts of the smoothing kernel:
//!
//! ```text
//! cargo build --release -p colloidem-fluid --example smoothing
//! RAYON_NUM_THREADS=1 valgrind --tool=callgrind \
//!     target/release/examples/smoothing implicit 5
//! ```
//!
//! The grid is 112 × 20 × 10 cells of 5 µm, periodic across y, the smoothing length one
//! cell (λ = 5 µm). In the middle 60 % of x, the cells with (i/8 + j/5) odd are blocked:
//! pillars of 8 × 5 cells through the whole height, in a checkerboard (6800 of the 22 400
//! cells). The first argument is the scheme (`implicit` or `explicit`), the second the
//! number of repetitions; each smooths a scalar field (M = 1), a vector field (M = 3) and
//! the two in lockstep (M = 4), each from the same fields. A third argument `scalar`,
//! `vector` or `lockstep` runs only that one (the others stay unsmoothed), so that the
//! difference of the instruction counts at R and at 0 repetitions, divided by R, the
//! cells, M and the steps, is the cost per cell, component and step of one smoothing
//! (the gather and scatter included). Prints the steps and a checksum of the results'
//! bits (equal checksums: bitwise equal results).

use std::env;
use std::process::ExitCode;

use colloidem_core::Vec3;
use colloidem_fluid::Grid;
use colloidem_fluid::smoothing::{Smoother, SmoothingScheme};

/// FNV-1a over the bits of `values`, continuing from `hash`.
fn fold_bits(hash: u64, values: impl IntoIterator<Item = f64>) -> u64 {
    values.into_iter().fold(hash, |h, v| {
        v.to_bits()
            .to_le_bytes()
            .iter()
            .fold(h, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3))
    })
}

fn main() -> ExitCode {
    let args: Vec<String> = env::args().collect();
    let scheme = match args.get(1).map_or("implicit", String::as_str) {
        "implicit" => SmoothingScheme::Implicit,
        "explicit" => SmoothingScheme::Explicit,
        _ => {
            eprintln!("usage: smoothing implicit|explicit [repetitions] [scalar|vector|lockstep]");
            return ExitCode::FAILURE;
        }
    };
    let repetitions: usize = match args.get(2).map_or(Ok(5), |s| s.parse()) {
        Ok(n) => n,
        Err(e) => {
            eprintln!("repetitions: {e}");
            return ExitCode::FAILURE;
        }
    };
    let only = args.get(3).map(String::as_str);
    let h = 5e-6;
    let cells = [112, 20, 10];
    let hi = Vec3::new(
        cells[0] as f64 * h,
        cells[1] as f64 * h,
        cells[2] as f64 * h,
    );
    let grid = match Grid::new(Vec3::zeros(), hi, cells, [false, true, false]) {
        Ok(g) => g,
        Err(e) => {
            eprintln!("grid: {e}");
            return ExitCode::FAILURE;
        }
    };
    let (lo_i, hi_i) = (cells[0] / 5, cells[0] - cells[0] / 5);
    let blocked: Vec<bool> = (0..grid.len())
        .map(|c| {
            let [i, j, _] = grid.ijk(c);
            (lo_i..hi_i).contains(&i) && (i / 8 + j / 5) % 2 == 1
        })
        .collect();
    let mut smoother = match Smoother::new(&grid, h, &blocked, scheme) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("smoother: {e}");
            return ExitCode::FAILURE;
        }
    };
    // deterministic, rough fields: every cell differs from its neighbours
    let value = |c: usize, a: usize| ((c * 7919 + a * 104_729) % 1009) as f64 / 1009.0;
    let scalar0: Vec<f64> = (0..grid.len()).map(|c| value(c, 0)).collect();
    let vector0: Vec<Vec3> = (0..grid.len())
        .map(|c| Vec3::new(value(c, 1), value(c, 2) - 0.5, 2.0 * value(c, 3)))
        .collect();
    // each repetition smooths the same fields, so the checksum is of the last results
    let (mut scalar, mut vector) = (scalar0.clone(), vector0.clone());
    let (mut pair_scalar, mut pair_vector) = (scalar0.clone(), vector0.clone());
    let runs = |kind: &str| only.is_none_or(|o| o == kind);
    for _ in 0..repetitions {
        let mut repetition = || -> colloidem_core::error::Result<()> {
            if runs("scalar") {
                scalar.copy_from_slice(&scalar0);
                smoother.smooth(&mut scalar)?;
            }
            if runs("vector") {
                vector.copy_from_slice(&vector0);
                smoother.smooth_vec(&mut vector)?;
            }
            if runs("lockstep") {
                pair_scalar.copy_from_slice(&scalar0);
                pair_vector.copy_from_slice(&vector0);
                smoother.smooth_with_vec(&mut pair_scalar, &mut pair_vector)?;
            }
            Ok(())
        };
        if let Err(e) = repetition() {
            eprintln!("smoothing: {e}");
            return ExitCode::FAILURE;
        }
    }
    let components = |v: &[Vec3]| v.iter().flat_map(|v| [v.x, v.y, v.z]).collect::<Vec<_>>();
    let hash = [
        scalar,
        components(&vector),
        pair_scalar,
        components(&pair_vector),
    ]
    .into_iter()
    .fold(0xcbf2_9ce4_8422_2325, fold_bits);
    println!(
        "{} cells ({} blocked), {scheme:?}, {} steps, {repetitions} repetitions, checksum \
         {hash:016x}",
        grid.len(),
        blocked.iter().filter(|&&b| b).count(),
        smoother.steps()
    );
    ExitCode::SUCCESS
}
