//! Tests of the smoothing: conservation with constants and blocked cells kept, the spread
//! of a particle, vector and lockstep fields equal to the scalar one on any thread count,
//! symmetry and the residual bound, and the explicit scheme.

use super::*;
use crate::voidage::tests::Rng;

fn mixed_grid() -> Grid {
    Grid::new(
        Vec3::zeros(),
        Vec3::new(1.0, 0.8, 0.6),
        [10, 8, 5],
        [true, false, true],
    )
    .unwrap()
}

fn some_blocked(g: &Grid) -> Vec<bool> {
    (0..g.len())
        .map(|c| g.ijk(c)[1] == 0 || c % 17 == 3)
        .collect()
}

fn unit_grid(cells: usize, periodic: [bool; 3]) -> Grid {
    Grid::new(
        Vec3::zeros(),
        Vec3::new(1.0, 1.0, 1.0),
        [cells; 3],
        periodic,
    )
    .unwrap()
}

/// (I − λ²∇²_h) x written out face by face, independently of [`Smoother`]'s masks.
fn reference_apply(g: &Grid, length: f64, blocked: &[bool], x: &[f64]) -> Vec<f64> {
    let h = g.spacing();
    let is_blocked = |c: usize| !blocked.is_empty() && blocked[c];
    (0..g.len())
        .map(|c| {
            if is_blocked(c) {
                return x[c];
            }
            let faces = neighbours(g.cells, g.periodic, g.ijk(c), c);
            let mut y = x[c];
            for (f, d) in faces.into_iter().enumerate() {
                if let Some(d) = d
                    && d != c
                    && !is_blocked(d)
                {
                    y += length * length / (h[f / 2] * h[f / 2]) * (x[c] - x[d]);
                }
            }
            y
        })
        .collect()
}

#[test]
fn smoothing_conserves_the_integral_and_keeps_constants_and_blocked_cells() {
    let g = mixed_grid();
    let blocked = some_blocked(&g);
    let mut rng = Rng(3);
    let before: Vec<f64> = (0..g.len()).map(|_| rng.next()).collect();
    for mask in [&[][..], &blocked[..]] {
        let mut f = before.clone();
        smooth(&g, &mut f, 0.25, mask).unwrap();
        let sum = |f: &[f64]| f.iter().sum::<f64>();
        let error = (sum(&f) / sum(&before) - 1.0).abs();
        eprintln!(
            "smoothing conservation error {error:.1e} (blocked cells: {})",
            !mask.is_empty()
        );
        assert!(error < 1e-14);
        assert!(f.iter().all(|&v| v >= 0.0));
        // it smooths: the variance drops
        let var = |f: &[f64]| {
            let m = sum(f) / f.len() as f64;
            f.iter().map(|v| (v - m) * (v - m)).sum::<f64>()
        };
        assert!(var(&f) < 0.3 * var(&before));
        for (c, &b) in mask.iter().enumerate() {
            if b {
                assert_eq!(f[c], before[c]);
            }
        }
        // and it solves (I − λ²∇²) ξ_new = ξ_old to the bound on ‖r‖/‖ξ_old‖
        let back = reference_apply(&g, 0.25, mask, &f);
        let norm = |v: &mut dyn Iterator<Item = f64>| v.map(|x| x * x).sum::<f64>().sqrt();
        let residual = norm(&mut back.iter().zip(&before).map(|(a, b)| a - b))
            / norm(&mut before.iter().copied());
        assert!(residual <= SMOOTH_TOLERANCE, "{residual:e}");
    }
    let mut constant = vec![0.3; g.len()];
    smooth(&g, &mut constant, 0.25, &blocked).unwrap();
    assert!(constant.iter().all(|&v| (v - 0.3).abs() < 1e-13));
    let mut f = before.clone();
    smooth(&g, &mut f, 0.0, &[]).unwrap();
    assert_eq!(f, before);
}

#[test]
fn smoothing_spreads_a_particle_symmetrically_over_about_its_size() {
    let g = unit_grid(21, [true; 3]);
    let mut f = vec![0.0; g.len()];
    let centre = g.index(10, 10, 10);
    f[centre] = 1.0;
    smooth(&g, &mut f, 1.0 / 21.0, &[]).unwrap(); // λ = one cell
    let at = |i: usize, j: usize, k: usize| f[g.index(i, j, k)];
    assert!((at(11, 10, 10) - at(9, 10, 10)).abs() < 1e-15);
    assert!((at(11, 10, 10) - at(10, 11, 10)).abs() < 1e-15);
    assert!((at(10, 10, 11) - at(10, 9, 10)).abs() < 1e-15);
    assert!(at(10, 10, 10) > at(11, 10, 10) && at(11, 10, 10) > at(12, 10, 10));
    assert!((f.iter().sum::<f64>() - 1.0).abs() < 1e-13);
}

#[test]
fn smoothing_a_vector_field_conserves_each_component() {
    let g = mixed_grid();
    let mut rng = Rng(5);
    let before: Vec<Vec3> = (0..g.len())
        .map(|_| Vec3::new(rng.next(), -rng.next(), rng.next() - 0.5))
        .collect();
    let mut f = before.clone();
    smooth_vec(&g, &mut f, 0.2, &some_blocked(&g)).unwrap();
    let (a, b) = (f.iter().sum::<Vec3>(), before.iter().sum::<Vec3>());
    assert!((a - b).norm() < 1e-13 * b.norm());
    assert!(smooth(&g, &mut [0.0; 3], 0.2, &[]).is_err());
    assert!(smooth(&g, &mut vec![0.0; g.len()], -1.0, &[]).is_err());
}

#[test]
fn vector_and_lockstep_smoothing_are_the_scalar_one_for_any_thread_count() {
    // 40³ cells: above PARALLEL_CELLS, so the blocks run in parallel
    let g = Grid::new(
        Vec3::zeros(),
        Vec3::new(1.0, 1.0, 1.0),
        [40, 40, 40],
        [true, false, true],
    )
    .unwrap();
    let blocked = some_blocked(&g);
    let mut rng = Rng(11);
    let before: Vec<Vec3> = (0..g.len())
        .map(|_| Vec3::new(rng.next(), rng.next() - 0.5, 2.0 * rng.next()))
        .collect();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut f = before.clone();
            smooth_vec(&g, &mut f, 0.03, &blocked).unwrap();
            f
        })
    };
    let serial = run(1);
    assert_eq!(serial, run(3));
    // the same polynomial on each column: exactly the scalar smoothing
    for a in 0..3 {
        let mut f: Vec<f64> = before.iter().map(|v| v[a]).collect();
        smooth(&g, &mut f, 0.03, &blocked).unwrap();
        assert!(
            f.iter().zip(&serial).all(|(s, v)| *s == v[a]),
            "component {a}"
        );
    }
    // a scalar and a vector field in lockstep: each exactly its own smoothing
    let scalar: Vec<f64> = before.iter().map(|v| v.x * v.y + 1.0).collect();
    let (mut a, mut b) = (scalar.clone(), before.clone());
    let mut s = Smoother::new(&g, 0.03, &blocked, SmoothingScheme::Implicit).unwrap();
    s.smooth_with_vec(&mut a, &mut b).unwrap();
    let mut alone = scalar;
    smooth(&g, &mut alone, 0.03, &blocked).unwrap();
    assert_eq!(a, alone);
    assert_eq!(b, serial);
    assert!(s.smooth_with_vec(&mut [0.0; 3], &mut b).is_err());
}

#[test]
fn smoothing_is_symmetric_and_meets_its_residual_bound_on_a_point_source() {
    let g = mixed_grid();
    let blocked = some_blocked(&g);
    let mut rng = Rng(7);
    let a: Vec<f64> = (0..g.len()).map(|_| rng.next()).collect();
    let b: Vec<f64> = (0..g.len()).map(|_| rng.next() - 0.5).collect();
    let (mut sa, mut sb) = (a.clone(), b.clone());
    let mut s = Smoother::new(&g, 0.25, &blocked, SmoothingScheme::Implicit).unwrap();
    s.smooth(&mut sa).unwrap();
    s.smooth(&mut sb).unwrap();
    let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(p, q)| p * q).sum::<f64>();
    let (ab, ba) = (dot(&sa, &b), dot(&a, &sb));
    // round-off of sums over 400 cells
    assert!(
        (ab - ba).abs() < 1e-13 * ab.abs().max(ba.abs()),
        "{ab} vs {ba}"
    );
    // a point source (a particle in one cell): the residual bound of the solve
    let mut f = vec![0.0; g.len()];
    let c = g.index(4, 4, 2);
    assert!(!blocked[c]);
    f[c] = 1.0;
    let source = f.clone();
    s.smooth(&mut f).unwrap();
    let back = reference_apply(&g, 0.25, &blocked, &f);
    let residual = back
        .iter()
        .zip(&source)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt();
    assert!(residual <= SMOOTH_TOLERANCE, "{residual:e}");
    assert!((f.iter().sum::<f64>() - 1.0).abs() < 1e-14);
    // a smoothing over far more cells than the grid is refused, naming the length
    let msg = Smoother::new(&g, 10.0, &[], SmoothingScheme::Implicit)
        .err()
        .unwrap()
        .to_string();
    assert!(msg.contains("smoothing length"), "{msg}");
}

/// The explicit scheme: conservative, constant-preserving, blocked cells kept,
/// symmetric to round-off and positive (every value within the range before, the
/// weights being non-negative and summing to one), on the mixed grid with blocked
/// cells; N = ⌈(8/3) λ² Σ 1/h_a²⌉ steps by hand.
#[test]
fn explicit_smoothing_is_conservative_symmetric_and_positive() {
    let g = mixed_grid();
    let blocked = some_blocked(&g);
    let length = 0.25;
    // h = (0.1, 0.1, 0.12): (8/3)(6.25 + 6.25 + 4.34) = 44.9
    let mut s = Smoother::new(&g, length, &blocked, SmoothingScheme::Explicit).unwrap();
    assert_eq!(s.op.steps, 45);
    let mut rng = Rng(13);
    let a: Vec<f64> = (0..g.len()).map(|_| rng.next()).collect();
    let b: Vec<f64> = (0..g.len()).map(|_| rng.next() - 0.5).collect();
    let (mut sa, mut sb) = (a.clone(), b.clone());
    s.smooth(&mut sa).unwrap();
    s.smooth(&mut sb).unwrap();
    let sum = |f: &[f64]| f.iter().sum::<f64>();
    assert!((sum(&sa) / sum(&a) - 1.0).abs() < 1e-14);
    let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(p, q)| p * q).sum::<f64>();
    let (ab, ba) = (dot(&sa, &b), dot(&a, &sb));
    assert!(
        (ab - ba).abs() < 1e-13 * ab.abs().max(ba.abs()),
        "{ab} vs {ba}"
    );
    let (lo, hi) = a
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), &v| (l.min(v), h.max(v)));
    assert!(sa.iter().all(|&v| v >= lo && v <= hi));
    for (c, &k) in blocked.iter().enumerate() {
        if k {
            assert_eq!(sa[c], a[c]);
        }
    }
    let mut constant = vec![0.3; g.len()];
    s.smooth(&mut constant).unwrap();
    assert!(constant.iter().all(|&v| (v - 0.3).abs() < 1e-13));
    // a point source stays non-negative (the implicit solve's polynomial need not)
    let mut f = vec![0.0; g.len()];
    f[g.index(4, 4, 2)] = 1.0;
    s.smooth(&mut f).unwrap();
    assert!(f.iter().all(|&v| v >= 0.0) && (sum(&f) - 1.0).abs() < 1e-14);
}

/// Both schemes spread a point source by 2λ² per axis (second moment on a periodic
/// grid large enough for the tails: 41³ cells, λ = 1.5 h): exact for the explicit
/// steps (N · 2 (λ²/(N h²)) h² = 2λ²), and for the exact implicit step, here to the
/// solve's residual bound.
#[test]
fn both_schemes_spread_a_point_by_two_length_squared_per_axis() {
    let n = 41;
    let g = unit_grid(n, [true; 3]);
    let h = 1.0 / n as f64;
    let length = 1.5 * h;
    for (scheme, tol) in [
        (SmoothingScheme::Explicit, 1e-12),
        (SmoothingScheme::Implicit, 1e-4),
    ] {
        let mut f = vec![0.0; g.len()];
        let c = g.index(20, 20, 20);
        f[c] = 1.0;
        Smoother::new(&g, length, &[], scheme)
            .unwrap()
            .smooth(&mut f)
            .unwrap();
        for a in 0..3 {
            let moment: f64 = (0..g.len())
                .map(|i| {
                    let d = (g.ijk(i)[a] as f64 - 20.0) * h;
                    d * d * f[i]
                })
                .sum();
            let want = 2.0 * length * length;
            assert!(
                (moment / want - 1.0).abs() < tol,
                "{scheme:?} axis {a}: {moment:e} against {want:e}"
            );
        }
    }
}
