//! Tests of the neighbour lists (against brute force, every periodicity, serial vs
//! parallel, buffer reuse, rebuild policy) and of the Morton ordering; timings ignored.

use super::morton::spread3;
use super::*;
use std::time::Instant;

/// xorshift64* in [0, 1).
struct Rng(u64);
impl Rng {
    fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1)
    }
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
    fn below(&mut self, n: usize) -> usize {
        ((self.next() * n as f64) as usize).min(n - 1)
    }
}

fn combos() -> impl Iterator<Item = [bool; 3]> {
    (0..8).map(|m| [m & 1 != 0, m & 2 != 0, m & 4 != 0])
}

/// Random polydisperse configuration; some particles sit on or just inside the faces,
/// some are given as periodic images (shifted by whole box lengths), some lie slightly
/// outside the box on non-periodic axes.
fn config(rng: &mut Rng, d: &Domain, n: usize, r0: f64) -> (Vec<Vec3>, Vec<f64>) {
    let l = d.lengths();
    let mut x = Vec::with_capacity(n);
    let mut r = Vec::with_capacity(n);
    for _ in 0..n {
        let mut p = Vec3::zeros();
        for k in 0..3 {
            let u = match rng.below(10) {
                0 => rng.range(0.0, 1e-3 * r0),
                1 => l[k] - rng.range(0.0, 1e-3 * r0),
                2 => 0.0,
                _ => rng.range(0.0, l[k]),
            };
            p[k] = d.lo[k] + u;
            if d.periodic[k] && rng.below(5) == 0 {
                p[k] += l[k] * (rng.below(5) as f64 - 2.0);
            } else if !d.periodic[k] && rng.below(20) == 0 {
                p[k] += if u < 0.5 * l[k] { -0.3 * r0 } else { 0.3 * r0 };
            }
        }
        x.push(p);
        r.push(r0 * rng.range(0.5, 1.5));
    }
    (x, r)
}

fn brute(d: &Domain, x: &[Vec3], r: &[f64], extra: f64) -> Vec<Vec<u32>> {
    (0..x.len())
        .map(|i| {
            (0..x.len())
                .filter(|&j| {
                    let cut = r[i] + r[j] + extra;
                    j != i && d.minimum_image(x[j] - x[i]).norm_squared() < cut * cut
                })
                .map(|j| j as u32)
                .collect()
        })
        .collect()
}

fn check_invariants(nl: &NeighborList, n: usize) {
    assert_eq!(nl.len(), n);
    assert_eq!(nl.offsets.len(), n + 1);
    assert_eq!(*nl.offsets.last().unwrap() as usize, nl.indices.len());
    for i in 0..n {
        let l = nl.neighbors(i);
        assert!(
            l.windows(2).all(|w| w[0] < w[1]),
            "list {i} not strictly ascending: {l:?}"
        );
        for &j in l {
            assert_ne!(j as usize, i);
            assert!(
                nl.neighbors(j as usize).binary_search(&(i as u32)).is_ok(),
                "{j} in list({i}) but not {i} in list({j})"
            );
        }
    }
    assert_eq!(nl.indices.len() % 2, 0);
    // the half list: every unordered pair once, in the slots of its lower index, and
    // every lower entry pointing at the slot of its pair
    let half = nl.half_offsets();
    assert_eq!(half.len(), n + 1);
    assert_eq!(half[n] as usize, nl.pair_count());
    for i in 0..n {
        let upper: Vec<u32> = nl
            .neighbors(i)
            .iter()
            .copied()
            .filter(|&j| j as usize > i)
            .collect();
        assert_eq!(nl.upper_neighbors(i), &upper[..], "upper list of {i}");
        assert_eq!((half[i + 1] - half[i]) as usize, upper.len());
        let (lower, slots) = nl.lower_neighbors(i);
        assert_eq!(lower.len() + upper.len(), nl.neighbors(i).len());
        for (&j, &s) in lower.iter().zip(slots) {
            let j = j as usize;
            assert!(j < i);
            assert!(half[j] <= s && s < half[j + 1], "slot {s} of ({j}, {i})");
            assert_eq!(nl.upper_neighbors(j)[(s - half[j]) as usize] as usize, i);
        }
    }
}

fn assert_matches_brute(nl: &NeighborList, d: &Domain, x: &[Vec3], r: &[f64], extra: f64) {
    let b = brute(d, x, r, extra);
    for (i, bi) in b.iter().enumerate() {
        assert_eq!(
            nl.neighbors(i),
            &bi[..],
            "particle {i}, periodic {:?}",
            d.periodic
        );
    }
    assert_eq!(nl.pair_count(), b.iter().map(Vec::len).sum::<usize>() / 2);
    check_invariants(nl, x.len());
}

#[test]
fn matches_brute_force_all_periodicities() {
    let (range, skin, r0) = (0.3, 0.2, 0.5);
    let mut rng = Rng::new(1);
    for per in combos() {
        let d = Domain::new(Vec3::new(-3.0, 1.0, 0.5), Vec3::new(17.0, 16.0, 25.5), per).unwrap();
        for n in [1, 2, 500, 5000] {
            let (x, r) = config(&mut rng, &d, n, r0);
            let mut nl = NeighborList::new(skin).unwrap();
            nl.build(&d, &x, &r, range).unwrap();
            if n >= 500 {
                assert!(nl.cells().iter().all(|&c| c >= 3), "{:?}", nl.cells());
            }
            assert_matches_brute(&nl, &d, &x, &r, range + skin);
            if n == 500 {
                // Monodisperse: every pair's cut-off equals the cell-size bound, the
                // configuration most sensitive to too-small cells.
                let r = vec![r0; n];
                nl.build(&d, &x, &r, range).unwrap();
                assert_matches_brute(&nl, &d, &x, &r, range + skin);
            }
            if n == 5000 {
                assert!(
                    nl.pair_count() > 5000,
                    "too few pairs to be a test: {}",
                    nl.pair_count()
                );
            }
        }
    }
}

#[test]
fn two_particles_through_periodic_faces() {
    let d = Domain::new(
        Vec3::zeros(),
        Vec3::new(10.0, 10.0, 10.0),
        [true, false, true],
    )
    .unwrap();
    let mut nl = NeighborList::new(0.1).unwrap();
    // Across the x face (and given as an image 2 boxes away), distance 0.9 < 1 + 0.1.
    let x = [Vec3::new(0.2, 5.0, 5.0), Vec3::new(9.3 + 20.0, 5.0, 5.0)];
    nl.build(&d, &x, &[0.5, 0.5], 0.0).unwrap();
    assert_eq!(nl.neighbors(0), &[1]);
    assert_eq!(nl.neighbors(1), &[0]);
    // Across y (not periodic): no pair.
    let x = [Vec3::new(5.0, 0.2, 5.0), Vec3::new(5.0, 9.7, 5.0)];
    nl.build(&d, &x, &[0.5, 0.5], 0.0).unwrap();
    assert_eq!(nl.pair_count(), 0);
    // Just beyond the cut-off: no pair; just inside: pair.
    for (gap, expect) in [(1.1 + 1e-9, 0), (1.1 - 1e-9, 1)] {
        let x = [
            Vec3::new(0.05, 5.0, 5.0),
            Vec3::new(0.05 - gap + 10.0, 5.0, 5.0),
        ];
        nl.build(&d, &x, &[0.5, 0.5], 0.0).unwrap();
        assert_eq!(nl.pair_count(), expect, "gap {gap}");
    }
}

#[test]
fn pairs_just_inside_the_cutoff_found_at_every_offset() {
    // Pairs aligned with an axis at 0.99999 × cut-off, slid across the whole box: any
    // cell edge below the cut-off puts some of them two cells apart. Edges just below
    // whole multiples of the cut-off (13.97, 9.93, 16.93) make rounding errors count.
    let (range, skin, a) = (0.3, 0.2, 0.5);
    let cut = 2.0 * a + range + skin;
    for per in combos() {
        let d = Domain::new(Vec3::zeros(), Vec3::new(20.95, 14.9, 25.4), per).unwrap();
        for k in 0..3 {
            let steps = 1000;
            let mut x = Vec::new();
            for s in 0..steps {
                let mut p = Vec3::new(0.37, 0.41, 0.43) + Vec3::new(1.0, 1.3, 0.7) * (s % 7) as f64;
                p[k] = d.lengths()[k] * s as f64 / steps as f64;
                let mut q = p;
                q[k] += 0.99999 * cut;
                x.push(p);
                x.push(q);
            }
            let r = vec![a; x.len()];
            let mut nl = NeighborList::new(skin).unwrap();
            nl.build(&d, &x, &r, range).unwrap();
            for s in 0..steps {
                let q_inside = per[k] || x[2 * s + 1][k] <= d.hi[k] + 0.3;
                if q_inside {
                    assert!(
                        nl.neighbors(2 * s).contains(&(2 * s as u32 + 1)),
                        "axis {k}, offset {s}, periodic {per:?}, cells {:?}",
                        nl.cells()
                    );
                }
            }
            assert_matches_brute(&nl, &d, &x, &r, range + skin);
        }
    }
}

#[test]
fn small_periodic_boxes_with_one_to_three_cells() {
    // reach = 2·r_max + range = 1.5 + 0.3 = 1.8 (box ≥ 3.6); cut-off 2.0.
    let (range, skin, r0) = (0.3, 0.2, 0.5);
    let mut rng = Rng::new(7);
    let mut seen = [false; 4];
    for per in combos() {
        for &(lx, ly, lz) in &[
            (3.61, 3.7, 3.65),
            (4.5, 6.3, 3.9),
            (6.1, 4.1, 9.0),
            (3.7, 8.5, 6.05),
            (20.0, 3.8, 4.9),
        ] {
            let d = Domain::new(
                Vec3::new(1.0, -2.0, 0.0),
                Vec3::new(1.0 + lx, -2.0 + ly, lz),
                per,
            )
            .unwrap();
            for n in [1, 2, 3, 40, 150] {
                let (x, mut r) = config(&mut rng, &d, n, r0);
                r[0] = 1.5 * r0; // r_max pinned so the box stays admissible
                let mut nl = NeighborList::new(skin).unwrap();
                nl.build(&d, &x, &r, range).unwrap();
                for c in nl.cells() {
                    seen[c.min(3)] = true;
                }
                assert_matches_brute(&nl, &d, &x, &r, range + skin);
            }
        }
    }
    assert!(
        seen[1] && seen[2] && seen[3],
        "cell counts covered: {seen:?}"
    );
}

#[test]
fn dense_tiny_box_every_image_once() {
    // Fully periodic box of edge exactly 2·reach: every particle near every other.
    let d = Domain::new(Vec3::zeros(), Vec3::new(2.0, 2.0, 2.0), [true; 3]).unwrap();
    let mut rng = Rng::new(3);
    let (x, _) = config(&mut rng, &d, 60, 0.5);
    let r = vec![0.5; 60];
    let mut nl = NeighborList::new(0.5).unwrap();
    nl.build(&d, &x, &r, 0.0).unwrap();
    assert_eq!(nl.cells(), [1, 1, 1]);
    assert_matches_brute(&nl, &d, &x, &r, 0.5);
}

#[test]
fn invalidate_forces_a_rebuild_and_a_new_generation() {
    let d = Domain::new(Vec3::zeros(), Vec3::new(10.0, 10.0, 10.0), [true; 3]).unwrap();
    let x = vec![Vec3::new(1.0, 1.0, 1.0), Vec3::new(2.0, 1.0, 1.0)];
    let r = vec![0.5, 0.5];
    let mut nl = NeighborList::new(0.1).unwrap();
    nl.build(&d, &x, &r, 0.0).unwrap();
    let g = nl.generation();
    assert!(!nl.needs_rebuild(&d, &x));
    nl.invalidate();
    assert!(nl.needs_rebuild(&d, &x));
    assert_ne!(nl.generation(), g);
    nl.build(&d, &x, &r, 0.0).unwrap();
    assert!(!nl.needs_rebuild(&d, &x));
    assert_eq!(nl.upper_neighbors(0), &[1]);
    assert_eq!(nl.lower_neighbors(1), (&[0u32][..], &[0u32][..]));
}

#[test]
fn errors_name_particle_and_axis() {
    let d = Domain::new(
        Vec3::zeros(),
        Vec3::new(10.0, 3.0, 10.0),
        [true, true, false],
    )
    .unwrap();
    let mut nl = NeighborList::new(0.1).unwrap();
    let mut x = vec![Vec3::new(1.0, 1.0, 1.0); 10];
    let r = vec![0.5; 10];
    x[7][2] = f64::NAN;
    let msg = nl.build(&d, &x, &r, 0.0).unwrap_err().to_string();
    assert!(msg.contains("particle 7"), "{msg}");
    x[7][2] = 1.0;
    nl.build(&d, &x, &r, 0.0).unwrap();
    // reach = 1 + 0.6 = 1.6: y edge 3 < 3.2.
    let msg = nl.build(&d, &x, &r, 0.6).unwrap_err().to_string();
    assert!(msg.contains("axis y"), "{msg}");
    assert!(msg.contains("3e0") && msg.contains("3.2e0"), "{msg}");
    // The same on a non-periodic axis is fine.
    let d2 = Domain {
        periodic: [true, false, false],
        ..d
    };
    nl.build(&d2, &x, &r, 0.6).unwrap();
    assert!(NeighborList::new(0.0).is_err());
    assert!(NeighborList::new(f64::NAN).is_err());
    assert!(nl.build(&d, &x, &r, -1.0).is_err());
    assert!(nl.build(&d, &x, &r[..9], 0.0).is_err());
    let mut r2 = r.clone();
    r2[4] = -0.1;
    let msg = nl.build(&d2, &x, &r2, 0.0).unwrap_err().to_string();
    assert!(msg.contains("particle 4"), "{msg}");
}

#[test]
fn needs_rebuild_tracks_skin_half_with_minimum_image() {
    let d = Domain::new(
        Vec3::zeros(),
        Vec3::new(10.0, 10.0, 10.0),
        [true, true, false],
    )
    .unwrap();
    let skin = 0.2;
    let mut nl = NeighborList::new(skin).unwrap();
    let mut x = vec![
        Vec3::new(5.0, 5.0, 5.0),
        Vec3::new(9.99, 3.0, 3.0),
        Vec3::new(1.0, 0.01, 3.0),
    ];
    let r = vec![0.5; 3];
    assert!(nl.needs_rebuild(&d, &x), "never built");
    nl.build(&d, &x, &r, 0.1).unwrap();
    assert_eq!(nl.builds(), 1);
    assert!(!nl.needs_rebuild(&d, &x));
    // Small moves, one across the x face with wrapping (raw difference ≈ L).
    x[0] += Vec3::new(0.04, -0.05, 0.03);
    x[1][0] += 0.4 * skin;
    d.wrap(&mut x[1]);
    assert!(x[1][0] < 1.0);
    assert!(!nl.needs_rebuild(&d, &x));
    // Beyond skin/2 across the y face.
    x[2][1] -= 0.51 * skin;
    d.wrap(&mut x[2]);
    assert!(x[2][1] > 9.0);
    assert!(nl.needs_rebuild(&d, &x));
    // Particle count changed.
    nl.build(&d, &x, &r, 0.1).unwrap();
    assert!(!nl.needs_rebuild(&d, &x));
    assert!(nl.needs_rebuild(&d, &x[..2]));
    // Along the non-periodic z a move of L is a move of L.
    let mut y = x.clone();
    y[0][2] += 10.0;
    assert!(nl.needs_rebuild(&d, &y));
    y[0][2] = f64::NAN;
    assert!(nl.needs_rebuild(&d, &y));
    assert_eq!(nl.builds(), 2);
}

fn random_box(
    n: usize,
    phi: f64,
    a: f64,
    per: [bool; 3],
    seed: u64,
) -> (Domain, Vec<Vec3>, Vec<f64>) {
    let l = (n as f64 * 4.0 / 3.0 * std::f64::consts::PI * a.powi(3) / phi).cbrt();
    let d = Domain::new(Vec3::zeros(), Vec3::new(l, l, l), per).unwrap();
    let mut rng = Rng::new(seed);
    let x = (0..n)
        .map(|_| Vec3::new(rng.range(0.0, l), rng.range(0.0, l), rng.range(0.0, l)))
        .collect();
    (d, x, vec![a; n])
}

#[test]
fn serial_and_parallel_builds_identical() {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    pool.install(|| {
        for (k, per) in combos().enumerate() {
            let mut rng = Rng::new(11 + k as u64);
            let d = Domain::new(Vec3::zeros(), Vec3::new(20.0, 14.0, 30.0), per).unwrap();
            let (x, r) = config(&mut rng, &d, 3000, 0.5);
            let mut a = NeighborList::new(0.2).unwrap();
            let mut b = NeighborList::new(0.2).unwrap();
            a.set_parallel_threshold(usize::MAX);
            b.set_parallel_threshold(0);
            a.build(&d, &x, &r, 0.3).unwrap();
            b.build(&d, &x, &r, 0.3).unwrap();
            assert!(
                b.chunks.iter().filter(|c| !c.is_empty()).count() > 1,
                "parallel path not taken"
            );
            assert_eq!(a.offsets, b.offsets);
            assert_eq!(a.indices, b.indices);
            assert!(a.pair_count() > 0);
        }
    });
}

#[test]
fn buffers_are_reused() {
    let (d, mut x, r) = random_box(4000, 0.3, 1.0, [true; 3], 5);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    for threshold in [usize::MAX, 0] {
        let mut nl = NeighborList::new(0.2).unwrap();
        nl.set_parallel_threshold(threshold);
        pool.install(|| nl.build(&d, &x, &r, 0.2)).unwrap();
        let mut rng = Rng::new(9);
        for p in &mut x {
            *p += Vec3::new(
                rng.range(-0.05, 0.05),
                rng.range(-0.05, 0.05),
                rng.range(-0.05, 0.05),
            );
        }
        pool.install(|| nl.build(&d, &x, &r, 0.2)).unwrap(); // capacities settle
        let ptrs = |nl: &NeighborList| {
            (
                nl.indices.as_ptr(),
                nl.offsets.as_ptr(),
                nl.grid.cpos.as_ptr(),
                nl.grid.cell_start.as_ptr(),
                nl.reference.as_ptr(),
                nl.chunks.as_ptr(),
                nl.chunks.iter().map(|c| c.as_ptr()).collect::<Vec<_>>(),
            )
        };
        let before = ptrs(&nl);
        let cap = nl.indices.capacity();
        assert_eq!(nl.chunks.is_empty(), threshold == usize::MAX);
        for _ in 0..3 {
            pool.install(|| nl.build(&d, &x, &r, 0.2)).unwrap();
            assert_eq!(ptrs(&nl), before);
            assert_eq!(nl.indices.capacity(), cap);
        }
    }
}

/// Mean and median of |i - j| over all listed neighbours.
fn index_distance(nl: &NeighborList) -> (f64, f64) {
    let mut d: Vec<f64> = (0..nl.len())
        .flat_map(|i| {
            nl.neighbors(i)
                .iter()
                .map(move |&j| (i as f64 - j as f64).abs())
        })
        .collect();
    d.sort_by(f64::total_cmp);
    (d.iter().sum::<f64>() / d.len() as f64, d[d.len() / 2])
}

#[test]
fn morton_order_is_a_permutation_and_improves_locality() {
    let n = 5000;
    let (d, x, _) = random_box(n, 0.3, 1.0, [true, false, true], 21);
    let mut rng = Rng::new(4);
    let r: Vec<f64> = (0..n).map(|_| rng.range(0.7, 1.3)).collect();
    let mut nl = NeighborList::new(0.2).unwrap();
    nl.build(&d, &x, &r, 0.2).unwrap();
    let (random, random_median) = index_distance(&nl);
    let order = morton_order(&d, &x, nl.cell_size().min());
    let mut seen = vec![false; n];
    for &k in &order {
        assert!(!seen[k as usize]);
        seen[k as usize] = true;
    }
    assert!(seen.iter().all(|&s| s));
    let (mut xs, mut rs) = (x.clone(), r.clone());
    apply_permutation(&order, &mut xs, &mut Vec::new());
    apply_permutation(&order, &mut rs, &mut Vec::new());
    let pairs = nl.pair_count();
    nl.build(&d, &xs, &rs, 0.2).unwrap();
    assert_eq!(nl.pair_count(), pairs);
    let (sorted, sorted_median) = index_distance(&nl);
    println!(
        "|i - j|: random order mean {random:.0} median {random_median:.0}; Morton mean {sorted:.0} median {sorted_median:.0}"
    );
    assert!(
        sorted < 0.2 * random,
        "mean |i - j|: random order {random}, Morton {sorted}"
    );
    assert!(
        sorted_median < 0.02 * random_median,
        "median |i - j|: random order {random_median}, Morton {sorted_median}"
    );
    // The buffered variant agrees, and ordering an ordered set is the identity.
    let (mut keys, mut o2) = (Vec::new(), Vec::new());
    morton_order_into(&d, &x, nl.cell_size().min(), &mut keys, &mut o2);
    assert_eq!(o2, order);
    let again = morton_order(&d, &xs, nl.cell_size().min());
    assert!(again.iter().enumerate().all(|(k, &o)| o as usize == k));
    // Degenerate inputs do not panic.
    assert_eq!(morton_order(&d, &x[..1], 0.0), vec![0]);
    assert!(morton_order(&d, &[], 1.0).is_empty());
}

#[test]
fn spread3_interleaves() {
    assert_eq!(spread3(0b111), 0b1001001);
    assert_eq!(spread3(0x1f_ffff), 0x1249_2492_4924_9249);
    let code = |x: u64, y: u64, z: u64| spread3(x) | (spread3(y) << 1) | (spread3(z) << 2);
    assert_eq!(code(1, 0, 0), 1);
    assert_eq!(code(0, 1, 0), 2);
    assert_eq!(code(0, 0, 1), 4);
    assert_eq!(code(2, 0, 0), 8);
}

/// Fastest of many single builds (the machine may be shared: the minimum filters out
/// preemption), s.
fn time_build(nl: &mut NeighborList, d: &Domain, x: &[Vec3], r: &[f64], range: f64) -> f64 {
    nl.build(d, x, r, range).unwrap();
    let reps = (20_000_000 / x.len()).clamp(20, 20_000);
    let mut best = f64::INFINITY;
    for _ in 0..reps {
        let t = Instant::now();
        nl.build(d, x, r, range).unwrap();
        best = best.min(t.elapsed().as_secs_f64());
    }
    best
}

fn sorted_box(n: usize, seed: u64) -> (Domain, Vec<Vec3>, Vec<f64>, f64, f64) {
    let a = 1e-6;
    let (range, skin) = (0.25 * a, 0.1 * a);
    let (d, mut x, mut r) = random_box(n, 0.3, a, [true; 3], seed);
    let order = morton_order(&d, &x, 2.0 * a + range + skin);
    apply_permutation(&order, &mut x, &mut Vec::new());
    apply_permutation(&order, &mut r, &mut Vec::new());
    (d, x, r, range, skin)
}

/// Build time per particle, 10k and 100k particles, φ = 0.3, 1 and 2 threads.
#[test]
#[ignore = "timing report"]
fn neighbor_build_timing() {
    for n in [10_000, 100_000] {
        let (d, x, r, range, skin) = sorted_box(n, 1);
        let (_, xr, rr) = random_box(n, 0.3, 1e-6, [true; 3], 1);
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut nl = NeighborList::new(skin).unwrap();
                let t = time_build(&mut nl, &d, &x, &r, range);
                let tr = time_build(&mut nl, &d, &xr, &rr, range);
                let t0 = Instant::now();
                let reps = 200;
                for _ in 0..reps {
                    assert!(!nl.needs_rebuild(&d, &xr));
                }
                let tc = t0.elapsed().as_secs_f64() / reps as f64;
                println!(
                    "N = {n:6}, {threads} thread(s): build {:6.1} ns/particle (Morton order), \
                     {:6.1} ns/particle (random order); {:.1} neighbours/particle, cells {:?}; \
                     needs_rebuild {:.2} ns/particle",
                    t / n as f64 * 1e9,
                    tr / n as f64 * 1e9,
                    2.0 * nl.pair_count() as f64 / n as f64,
                    nl.cells(),
                    tc / n as f64 * 1e9
                );
            });
        }
    }
}

/// Serial vs 2-thread build times around the threshold.
#[test]
#[ignore = "timing report"]
fn neighbor_parallel_threshold() {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    pool.install(|| {
        for n in [250, 500, 750, 1000, 1500, 2000, 3000, 4000, 8000] {
            let (d, x, r, range, skin) = sorted_box(n, 2);
            let mut nl = NeighborList::new(skin).unwrap();
            nl.set_parallel_threshold(usize::MAX);
            let ts = time_build(&mut nl, &d, &x, &r, range);
            nl.set_parallel_threshold(0);
            let tp = time_build(&mut nl, &d, &x, &r, range);
            println!(
                "N = {n:5}: serial {:8.1} µs, 2 threads {:8.1} µs, speed-up {:.2}",
                ts * 1e6,
                tp * 1e6,
                ts / tp
            );
        }
        for n in [4096, 16384, 32768, 65536, 262144] {
            let (d, x, r, _, skin) = sorted_box(n, 3);
            let mut nl = NeighborList::new(skin).unwrap();
            nl.build(&d, &x, &r, 0.0).unwrap();
            let reps = (20_000_000 / n).max(10);
            let t = Instant::now();
            for _ in 0..reps {
                assert!(
                    !x.iter()
                        .zip(&nl.reference)
                        .any(|(a, b)| (a - b).norm_squared() > 0.25 * skin * skin)
                );
            }
            let ts = t.elapsed().as_secs_f64() / reps as f64;
            let t = Instant::now();
            for _ in 0..reps {
                assert!(
                    !x.par_iter()
                        .zip(&nl.reference)
                        .with_min_len(4096)
                        .any(|(a, b)| (a - b).norm_squared() > 0.25 * skin * skin)
                );
            }
            let tp = t.elapsed().as_secs_f64() / reps as f64;
            println!(
                "needs_rebuild N = {n:6}: serial {:8.2} µs, 2 threads {:8.2} µs",
                ts * 1e6,
                tp * 1e6
            );
        }
    });
}

#[test]
fn plain_rows_need_no_image_until_the_next_build() {
    // periodic x and y, a wall-bounded z; spheres of unit diameter in a box of 24 × 30 ×
    // 12 at skin 0.4: a margin of 1 + 0.8 = 1.8 from the periodic faces
    let d = Domain::new(
        Vec3::zeros(),
        Vec3::new(24.0, 30.0, 12.0),
        [true, true, false],
    )
    .unwrap();
    let mut rng = Rng::new(7);
    let skin = 0.4;
    let (mut plain_pairs, mut other_pairs) = (0, 0);
    for round in 0..20 {
        let n = 600;
        let x: Vec<Vec3> = (0..n)
            .map(|_| {
                Vec3::new(
                    rng.range(0.0, 24.0),
                    rng.range(0.0, 30.0),
                    rng.range(0.0, 12.0),
                )
            })
            .collect();
        let r = vec![0.5; n];
        let mut nl = NeighborList::new(skin).unwrap();
        nl.build(&d, &x, &r, 0.0).unwrap();
        // every particle moves just under skin/2 and is wrapped as the integrator does
        let moved: Vec<Vec3> = x
            .iter()
            .map(|x0| {
                let u = Vec3::new(
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                );
                let mut y = x0 + u * (0.499 * skin / u.norm().max(1e-12));
                d.wrap(&mut y);
                y
            })
            .collect();
        assert!(!nl.needs_rebuild(&d, &moved), "round {round}");
        for i in 0..n {
            for &j in nl.upper_neighbors(i) {
                let raw = moved[j as usize] - moved[i];
                let image = d.minimum_image(raw);
                if nl.plain_row(i) {
                    assert_eq!(raw, image, "round {round}, pair ({i}, {j})");
                    plain_pairs += 1;
                } else {
                    other_pairs += 1;
                }
            }
        }
    }
    // both kinds occur, and the rows near the faces are never plain
    assert!(
        plain_pairs > 0 && other_pairs > 0,
        "{plain_pairs} {other_pairs}"
    );
    // 0 is within the margin, 1 (its partner) and 2 are not: only row 0 is not plain
    let x = vec![
        Vec3::new(1.7, 15.0, 6.0),
        Vec3::new(2.5, 15.0, 6.0),
        Vec3::new(12.0, 15.0, 6.0),
    ];
    let mut nl = NeighborList::new(skin).unwrap();
    nl.build(&d, &x, &[0.5; 3], 0.0).unwrap();
    assert_eq!(nl.upper_neighbors(0), &[1]);
    assert_eq!(
        (nl.plain_row(0), nl.plain_row(1), nl.plain_row(2)),
        (false, true, true)
    );
}
