//! Void fraction ε of the fluid cells (SPEC §5): the solid volume that each sphere puts
//! into each cell ("centre" or "divided" method) and the voidage with its floor ε_min.
//!
//! One coupling step chains them with the smoothing of [`crate::smoothing`]:
//! [`solid_volume`] (radii already multiplied by the hydrodynamic radius factor, e.g.
//! 0.975 for microgels) → smoothing with λ_s ≈ d_p → [`voidage_from_solid`] with ε_min (e.g. 0.1 for permeable microgels). Smoothing
//! before the floor spreads an over-full cell's excess into its neighbours
//! conservatively, so the floor (the one non-conservative step) rarely has anything to
//! remove; what it removes is returned so that the caller can report it.
//!
//! Solid volume put into a cell that the fluid treats as solid (a wall cell) stays
//! there: the smoothing does not move volume across blocked cells.

use std::f64::consts::PI;

use colloidem_core::Vec3;
use colloidem_core::error::{Check, Error, Result};
use nalgebra::{Rotation3, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::grid::{Grid, check_cells};

/// How a sphere's volume is apportioned to the cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum VoidageMethod {
    /// The whole volume goes to the cell holding the centre (cheap; ε jumps by a whole
    /// particle volume when a centre crosses a face, so use cells ≳ 3 d_p).
    Centre,
    /// The sphere is split into equal-volume sub-volumes whose centroids ("markers")
    /// apportion it to the cells they fall in (SPEC §5 "divided"; CFDEM's divided
    /// method uses 29). `markers` is the least number wanted: the layout used is the
    /// smallest of [`VoidageMethod::marker_count`]'s sequence 8, 40, 112, 240, 440, 728,
    /// … (shells × angular sectors, see [`marker_offsets`]) holding at least that many,
    /// so 29 gives 40. Valid: 1 to [`MAX_MARKERS`].
    Divided {
        /// Least number of sub-volumes per particle.
        markers: usize,
    },
}

/// The largest `markers` accepted by [`VoidageMethod::Divided`].
pub const MAX_MARKERS: usize = 10_000;

impl VoidageMethod {
    /// Checks `markers` of the divided method (1 to [`MAX_MARKERS`]).
    pub fn validated(self) -> Result<Self> {
        if let VoidageMethod::Divided { markers } = self {
            Check::new("voidage.markers", "1", markers as f64).within(1.0, MAX_MARKERS as f64)?;
        }
        Ok(self)
    }

    /// Number of sub-volumes a particle is actually split into: 1 for the centre
    /// method; 4K(K+1)(2K+1)/3 for the divided method with K shells, K the least shell
    /// count reaching the requested `markers`.
    pub fn marker_count(&self) -> usize {
        match *self {
            VoidageMethod::Centre => 1,
            VoidageMethod::Divided { markers } => markers_in(shells_for(markers)),
        }
    }
}

/// Markers of a layout with `shells` shells: shell k holds 8k² sub-volumes.
fn markers_in(shells: usize) -> usize {
    4 * shells * (shells + 1) * (2 * shells + 1) / 3
}

/// The least shell count whose layout has at least `markers` sub-volumes.
fn shells_for(markers: usize) -> usize {
    (1..)
        .find(|&k| markers_in(k) >= markers)
        .expect("markers_in grows without bound")
}

/// Volume of a sphere of radius `r`, 4/3 π r³ (m³).
pub fn sphere_volume(r: f64) -> f64 {
    4.0 / 3.0 * PI * r * r * r
}

/// Marker offsets of the divided method on the unit sphere (multiply by the radius),
/// each standing for the volume 4π/(3N). Layout with K shells, N = 4K(K+1)(2K+1)/3:
/// 1. Equal-volume sub-volumes: shell k = 1…K spans r ∈ [r_{k−1}, r_k] with
///    r_k = (N_k/N)^{1/3}, N_k = 4k(k+1)(2k+1)/3, so it holds the fraction 8k²/N of the
///    volume; it is cut into 2k bands of equal width in z = cos θ and 4k sectors of equal
///    width in the azimuth φ. The map (r³, cos θ, φ) → x preserves volume, so the 8k²
///    pieces of a shell have equal volumes 4π/(3N), and they are near-isotropic
///    (thickness ≈ 1/K, width ≈ 1.25/K radii). Each piece is represented by its
///    centroid (r̄ = ¾ (r₁⁴ − r₀⁴)/(r₁³ − r₀³), ⟨sin θ⟩ = [z√(1−z²) + asin z]/(2Δz)
///    over the band, ⟨cos φ⟩ = Δ(sin φ)/Δφ, ⟨sin φ⟩ = −Δ(cos φ)/Δφ), computed in the
///    first octant and mirrored to the other seven.
/// 2. Mirror images share coordinates, and markers sharing one cross a cell face
///    together. So each shell is turned by R_z(α) R_y(β) R_x(γ), with α + β + γ at most
///    half the least distance (in radii) of its unit centroid directions to a coordinate
///    plane, split by Roberts' R₃ recurrence, frac(½ + k a) with a = (0.7549, 0.5698,
///    0.4302): mirror images no longer share coordinates, every marker stays in its
///    octant (exactly N/8 per octant), and central symmetry is exact (R(−v) = −R v).
/// 3. Each coordinate is replaced by the quantile of its rank: the j-th smallest x of
///    the N markers becomes Q((j + ½)/N), Q the inverse of the sphere's marginal
///    distribution F(s) = ½ + ¾ s − ¼ s³ (likewise y, z), applied as an odd function.
///    Ranks, hence signs and the joint arrangement, are kept; each axis projection
///    becomes the exact marginal at resolution 1/N. A marker moves by less than a
///    piece's size (≤ 0.29 radii at N = 40, 0.17 at N = 240), the outermost to
///    ≈ 1.03 radii.
///
/// Consequences (tests below): the markers' mean is exactly the centre; a single plane
/// cut (a cell face through the sphere) apportions the volume with an error ≤ 1/(2N),
/// whatever the offset (1.25 % of the volume at N = 40, 0.21 % at N = 240); a sphere
/// centred on a face, an edge or a corner splits exactly 2 × 50 %, 4 × 25 %, 8 × 12.5 %;
/// for arbitrary positions and cells of 0.5–2 radii, a cell's share is within 6.4 % of
/// the volume at N = 40, 4 % at N = 112 and 3 % at N = 240.
pub fn marker_offsets(shells: usize) -> Vec<Vec3> {
    let base = turned_centroids(shells);
    let n = base.len();
    let total = n as f64;
    let mut out = vec![Vec3::zeros(); n];
    let mut order: Vec<usize> = (0..n).collect();
    for a in 0..3 {
        order.sort_by(|&i, &j| base[i][a].total_cmp(&base[j][a]).then(i.cmp(&j)));
        for (rank, &i) in order.iter().enumerate() {
            let mirrored = n - 1 - rank;
            out[i][a] = if rank < mirrored {
                marginal_quantile((rank as f64 + 0.5) / total)
            } else {
                -marginal_quantile((mirrored as f64 + 0.5) / total)
            };
        }
    }
    out
}

/// Steps 1 and 2 of [`marker_offsets`]: the turned centroids of the equal-volume pieces.
fn turned_centroids(shells: usize) -> Vec<Vec3> {
    const R3: [f64; 3] = [
        0.754_877_666_246_692_7,
        0.569_840_290_998_053_3,
        0.430_159_709_001_946_7,
    ];
    let n = markers_in(shells);
    let total = n as f64;
    let band_integral = |z: f64| 0.5 * (z * (1.0 - z * z).max(0.0).sqrt() + z.asin());
    let mut base = Vec::with_capacity(n);
    for k in 1..=shells {
        let r0 = (markers_in(k - 1) as f64 / total).cbrt();
        let r1 = (markers_in(k) as f64 / total).cbrt();
        let r_bar = 0.75 * (r1.powi(4) - r0.powi(4)) / (r1.powi(3) - r0.powi(3));
        let dz = 1.0 / k as f64; // k bands over 0 ≤ z ≤ 1
        let dphi = 0.5 * PI / k as f64; // k sectors over 0 ≤ φ ≤ π/2
        let mut octant = Vec::with_capacity(k * k);
        for b in 0..k {
            let (z0, z1) = (b as f64 * dz, (b + 1) as f64 * dz);
            let sin_theta = (band_integral(z1) - band_integral(z0)) / dz;
            for m in 0..k {
                let (p0, p1) = (m as f64 * dphi, (m + 1) as f64 * dphi);
                let cos_phi = (p1.sin() - p0.sin()) / dphi;
                let sin_phi = (p0.cos() - p1.cos()) / dphi;
                octant.push(
                    Vec3::new(cos_phi * sin_theta, sin_phi * sin_theta, 0.5 * (z0 + z1)) * r_bar,
                );
            }
        }
        // the least distance of a unit centroid direction to a coordinate plane bounds
        // the turn, so that no marker leaves its octant
        let margin = octant
            .iter()
            .map(|c| c.min() / c.norm())
            .fold(f64::INFINITY, f64::min);
        let angle = |a: usize| 0.5 * margin * (0.5 + k as f64 * R3[a]).fract() / 3.0;
        let rotation = Rotation3::from_axis_angle(&Vector3::z_axis(), angle(0))
            * Rotation3::from_axis_angle(&Vector3::y_axis(), angle(1))
            * Rotation3::from_axis_angle(&Vector3::x_axis(), angle(2));
        for c in &octant {
            for sx in [1.0, -1.0] {
                for sy in [1.0, -1.0] {
                    // R(−v) = −R v exactly, so the set stays centrally symmetric
                    let v = rotation * Vec3::new(sx * c.x, sy * c.y, c.z);
                    base.push(v);
                    base.push(-v);
                }
            }
        }
    }
    base
}

/// Inverse of the unit sphere's marginal distribution F(s) = ½ + ¾ s − ¼ s³ on
/// [−1, 1]: the root in [−1, 1] of s³ − 3s + 4p − 2 = 0,
/// s = 2 cos(⅓ arccos(1 − 2p) − 2π/3).
fn marginal_quantile(p: f64) -> f64 {
    2.0 * ((1.0 - 2.0 * p).clamp(-1.0, 1.0).acos() / 3.0 - 2.0 * PI / 3.0).cos()
}

/// Unwrapped cell coordinate of `coord` along axis `a` (may lie outside the grid).
fn axis_cell(grid: &Grid, h: &Vec3, a: usize, coord: f64) -> i64 {
    ((coord - grid.lo[a]) / h[a]).floor() as i64
}

/// Flat index of the cell with unwrapped coordinates `u`: periodic axes wrap, a cell
/// beyond a bounded face is the boundary cell (so no volume is lost).
fn cell_index(grid: &Grid, u: [i64; 3]) -> usize {
    let c = [0, 1, 2].map(|a| {
        let n = grid.cells[a] as i64;
        (if grid.periodic[a] {
            u[a].rem_euclid(n)
        } else {
            u[a].clamp(0, n - 1)
        }) as usize
    });
    grid.index(c[0], c[1], c[2])
}

/// Flat index of the cell holding `x` (see [`cell_index`]).
fn cell_of_point(grid: &Grid, h: &Vec3, x: &Vec3) -> usize {
    cell_index(grid, [0, 1, 2].map(|a| axis_cell(grid, h, a, x[a])))
}

/// Particles per parallel task of the divided method; fixed, so the arithmetic does not
/// depend on the thread count.
const PARTICLE_CHUNK: usize = 256;

/// Particles from which the divided method runs in parallel.
const PARALLEL_PARTICLES: usize = 4 * PARTICLE_CHUNK;

/// Solid volume per cell (m³) of spheres at `x` (m) with radii `r` (m, already
/// multiplied by the hydrodynamic radius factor), written into `solid` (length
/// `grid.len()`, zeroed first). Mass-conservative: Σ solid = Σ 4/3 π r³ to round-off
/// (≈ 1e-15 relative), periodic axes wrap, and volume beyond a bounded face goes to
/// the boundary cell. Deterministic for any thread count: markers are summed per
/// particle in a fixed order (in parallel, O(N) work per particle), then added to the
/// cells serially in particle order.
pub fn solid_volume(
    grid: &Grid,
    method: VoidageMethod,
    x: &[Vec3],
    r: &[f64],
    solid: &mut [f64],
) -> Result<()> {
    let method = method.validated()?;
    if x.len() != r.len() {
        return Err(Error::Invalid {
            parameter: "particle radii".into(),
            reason: format!("{} radii for {} positions", r.len(), x.len()),
        });
    }
    check_cells(grid.len(), solid.len(), "solid volume field")?;
    for (xi, &ri) in x.iter().zip(r) {
        for a in 0..3 {
            Check::new("particle position", "m", xi[a]).finite()?;
        }
        Check::new("particle radius", "m", ri).non_negative()?;
    }
    solid.fill(0.0);
    let h = grid.spacing();
    match method {
        VoidageMethod::Centre => {
            for (xi, &ri) in x.iter().zip(r) {
                solid[cell_of_point(grid, &h, xi)] += sphere_volume(ri);
            }
        }
        VoidageMethod::Divided { markers } => {
            let offsets = marker_offsets(shells_for(markers));
            let share = 1.0 / offsets.len() as f64;
            let reach = |pick: fn(f64, f64) -> f64| {
                [0, 1, 2].map(|a| offsets.iter().map(|o| o[a]).reduce(pick).expect("markers"))
            };
            let (o_min, o_max) = (reach(f64::min), reach(f64::max));
            // per particle, the markers are summed in a local box of the cells the sphere
            // can reach (in marker order), then emitted in box order: O(N) per particle
            let apportion = |(xs, rs): (&[Vec3], &[f64])| {
                let mut out: Vec<(usize, f64)> = Vec::new();
                let mut local: Vec<f64> = Vec::new();
                for (xi, &ri) in xs.iter().zip(rs) {
                    let w = sphere_volume(ri) * share;
                    let low = [0, 1, 2].map(|a| axis_cell(grid, &h, a, xi[a] + ri * o_min[a]));
                    let m = [0, 1, 2].map(|a| {
                        (axis_cell(grid, &h, a, xi[a] + ri * o_max[a]) - low[a] + 1) as usize
                    });
                    if m[0] * m[1] * m[2] > offsets.len() {
                        // a sphere of many cells: no box, one entry per marker
                        for o in &offsets {
                            out.push((cell_of_point(grid, &h, &(xi + ri * o)), w));
                        }
                        continue;
                    }
                    local.clear();
                    local.resize(m[0] * m[1] * m[2], 0.0);
                    for o in &offsets {
                        let p = xi + ri * o;
                        let l = [0, 1, 2].map(|a| (axis_cell(grid, &h, a, p[a]) - low[a]) as usize);
                        local[(l[0] * m[1] + l[1]) * m[2] + l[2]] += w;
                    }
                    for (b, &v) in local.iter().enumerate() {
                        if v != 0.0 {
                            let l = [b / (m[1] * m[2]), (b / m[2]) % m[1], b % m[2]];
                            out.push((
                                cell_index(grid, [0, 1, 2].map(|a| low[a] + l[a] as i64)),
                                v,
                            ));
                        }
                    }
                }
                out
            };
            let parts: Vec<Vec<(usize, f64)>> = if x.len() >= PARALLEL_PARTICLES {
                x.par_chunks(PARTICLE_CHUNK)
                    .zip(r.par_chunks(PARTICLE_CHUNK))
                    .map(apportion)
                    .collect()
            } else {
                x.chunks(PARTICLE_CHUNK)
                    .zip(r.chunks(PARTICLE_CHUNK))
                    .map(apportion)
                    .collect()
            };
            for (c, v) in parts.into_iter().flatten() {
                solid[c] += v;
            }
        }
    }
    Ok(())
}

/// Voidage ε = 1 − solid/V_cell per cell into `out`, held within [min_voidage, 1]
/// (`min_voidage` strictly between 0 and 1, e.g. 0.1 for permeable microgels). Returns
/// the solid volume (m³) the floor discards: Σ max(0, solid − (1 − ε_min) V_cell). That
/// volume is simply dropped — it does not reappear elsewhere — so a non-zero value means
/// the voidage field no longer conserves the particle volume exactly; report it.
pub fn voidage_from_solid(
    grid: &Grid,
    solid: &[f64],
    min_voidage: f64,
    out: &mut [f64],
) -> Result<f64> {
    let eps_min = Check::new("minimum voidage", "1", min_voidage).between_open(0.0, 1.0)?;
    check_cells(grid.len(), solid.len(), "solid volume field")?;
    check_cells(grid.len(), out.len(), "voidage field")?;
    let v_cell = grid.cell_volume();
    let mut removed = 0.0;
    for (e, &s) in out.iter_mut().zip(solid) {
        let eps = 1.0 - s / v_cell;
        if eps < eps_min {
            removed += (eps_min - eps) * v_cell;
        }
        *e = eps.clamp(eps_min, 1.0);
    }
    Ok(removed)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::smoothing::smooth;

    /// SplitMix64: a small deterministic generator for the tests' packings.
    pub(crate) struct Rng(pub(crate) u64);

    impl Rng {
        /// Uniform in [0, 1).
        pub(crate) fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            (z ^ (z >> 31)) as f64 / (1u64 << 63) as f64 / 2.0
        }

        pub(crate) fn point(&mut self, lo: &Vec3, hi: &Vec3) -> Vec3 {
            Vec3::new(
                lo.x + (hi.x - lo.x) * self.next(),
                lo.y + (hi.y - lo.y) * self.next(),
                lo.z + (hi.z - lo.z) * self.next(),
            )
        }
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

    fn divided(markers: usize) -> VoidageMethod {
        VoidageMethod::Divided { markers }
    }

    #[test]
    fn marker_layout_has_the_sphere_centroid_and_marginals() {
        for shells in [1, 2, 3, 4, 5, 6, 16] {
            let o = marker_offsets(shells);
            let n = o.len();
            assert_eq!(n, markers_in(shells));
            let mean = o.iter().sum::<Vec3>() / n as f64;
            assert!(mean.norm() < 1e-15, "{shells} shells: centroid {mean}");
            let reach = o.iter().map(|p| p.norm()).fold(0.0, f64::max);
            assert!(reach < 1.04);
            // second moment → the sphere's 3/5 r²
            let m2 = o.iter().map(|p| p.norm_squared()).sum::<f64>() / n as f64;
            eprintln!("{n} markers: second moment {m2:.4} (sphere 0.6)");
            assert!(
                (m2 - 0.6).abs() < 0.04 / (shells * shells) as f64,
                "{shells}: {m2}"
            );
            // no two markers share a coordinate, so no group crosses a face at once
            for a in 0..3 {
                let mut c: Vec<f64> = o.iter().map(|p| p[a]).collect();
                c.sort_by(f64::total_cmp);
                assert!(c.windows(2).all(|w| w[1] > w[0]));
            }
            // exactly N/8 in each octant
            let mut octants = [0usize; 8];
            for p in &o {
                let i = [p.x, p.y, p.z].map(|c| usize::from(c > 0.0));
                octants[i[0] * 4 + i[1] * 2 + i[2]] += 1;
            }
            assert!(octants.iter().all(|&c| c == n / 8), "{octants:?}");
            // the quantile step moves a centroid by less than a piece's size
            let base = turned_centroids(shells);
            let moved = o
                .iter()
                .zip(&base)
                .map(|(p, q)| (p - q).norm())
                .fold(0.0, f64::max);
            eprintln!("{n} markers: farthest at {reach:.4} radii, moved ≤ {moved:.3} radii");
            assert!(moved < 1.25 / shells as f64);
        }
        assert_eq!(
            [1, 2, 3, 4, 5, 6].map(markers_in),
            [8, 40, 112, 240, 440, 728]
        );
        for p in [0.0, 0.1, 0.37, 0.5, 0.8, 1.0] {
            let s = marginal_quantile(p);
            assert!((0.5 + 0.75 * s - 0.25 * s * s * s - p).abs() < 1e-14, "{p}");
        }
    }

    #[test]
    fn requested_markers_round_up_to_a_layout() {
        assert_eq!(VoidageMethod::Centre.marker_count(), 1);
        assert_eq!(divided(1).marker_count(), 8);
        assert_eq!(divided(29).marker_count(), 40);
        assert_eq!(divided(40).marker_count(), 40);
        assert_eq!(divided(41).marker_count(), 112);
        for bad in [0, MAX_MARKERS + 1] {
            let msg = divided(bad).validated().unwrap_err().to_string();
            assert!(
                msg.contains("voidage.markers") && msg.contains("1 to 10000"),
                "{msg}"
            );
        }
        let json = serde_json::to_string(&divided(40)).unwrap();
        assert_eq!(json, r#"{"divided":{"markers":40}}"#);
        assert_eq!(
            serde_json::from_str::<VoidageMethod>(r#""centre""#).unwrap(),
            VoidageMethod::Centre
        );
    }

    #[test]
    fn sphere_far_from_faces_goes_entirely_to_its_cell() {
        let g = unit_grid(4, [false; 3]);
        let x = [Vec3::new(0.37, 0.62, 0.13)];
        let r = [0.1];
        let mut solid = vec![0.0; g.len()];
        for method in [VoidageMethod::Centre, divided(40), divided(240)] {
            solid_volume(&g, method, &x, &r, &mut solid).unwrap();
            let c = g.index(1, 2, 0);
            assert!((solid[c] / sphere_volume(0.1) - 1.0).abs() < 1e-14);
            assert_eq!(solid.iter().filter(|&&s| s != 0.0).count(), 1);
        }
    }

    #[test]
    fn sphere_on_a_face_edge_or_corner_splits_exactly_evenly() {
        let g = unit_grid(4, [false; 3]);
        let v = sphere_volume(0.1);
        let mut solid = vec![0.0; g.len()];
        let shares = |solid: &[f64]| -> Vec<f64> {
            solid.iter().filter(|&&s| s != 0.0).map(|s| s / v).collect()
        };
        for markers in [8, 40, 112, 240] {
            for a in 0..3 {
                let mut x = Vec3::new(0.375, 0.625, 0.375);
                x[a] = 0.5; // the face between cells 1 and 2 along axis a
                solid_volume(&g, divided(markers), &[x], &[0.1], &mut solid).unwrap();
                let s = shares(&solid);
                assert_eq!(s.len(), 2);
                assert_eq!(s[0], s[1], "axis {a}, {markers} markers");
                assert!((s[0] - 0.5).abs() < 1e-14);
                // the edge along axis a: four quarters
                let mut x = Vec3::new(0.5, 0.5, 0.5);
                x[a] = 0.375;
                solid_volume(&g, divided(markers), &[x], &[0.1], &mut solid).unwrap();
                let s = shares(&solid);
                let worst = s.iter().map(|s| (s - 0.25).abs()).fold(0.0, f64::max);
                assert!(
                    s.len() == 4 && worst < 1e-14,
                    "{markers} markers, axis {a}: {s:?}"
                );
            }
            solid_volume(
                &g,
                divided(markers),
                &[Vec3::new(0.5, 0.5, 0.5)],
                &[0.1],
                &mut solid,
            )
            .unwrap();
            let s = shares(&solid);
            let worst = s.iter().map(|s| (s - 0.125).abs()).fold(0.0, f64::max);
            assert!(s.len() == 8 && worst < 1e-14, "{markers} markers: {s:?}");
        }
    }

    /// Fraction of a unit sphere beyond a plane at distance s from its centre.
    fn cap_fraction(s: f64) -> f64 {
        (1.0 - s) * (1.0 - s) * (2.0 + s) / 4.0
    }

    #[test]
    fn off_centre_split_is_within_the_marker_resolution() {
        // a sphere at distance s from the face x_a = 0.5 (cells 1 | 2), s/r = 0 … 0.95
        let g = unit_grid(4, [false; 3]);
        let r = 0.1;
        let v = sphere_volume(r);
        let mut solid = vec![0.0; g.len()];
        for markers in [8, 40, 112, 240] {
            let mut worst: f64 = 0.0;
            for a in 0..3 {
                for step in 0..20 {
                    let s = 0.05 * step as f64;
                    let mut x = Vec3::new(0.375, 0.625, 0.375);
                    x[a] = 0.5 - s * r;
                    solid_volume(&g, divided(markers), &[x], &[r], &mut solid).unwrap();
                    let mut hi = [1, 2, 1];
                    hi[a] = 2;
                    let beyond = solid[g.index(hi[0], hi[1], hi[2])] / v;
                    worst = worst.max((beyond - cap_fraction(s)).abs());
                }
            }
            eprintln!("divided, {markers} markers: worst split error {worst:.4} of the volume");
            assert!(
                worst <= 0.5 / markers as f64 + 1e-12,
                "{markers} markers: {worst}"
            );
        }
    }

    #[test]
    fn cells_get_the_sphere_volume_they_cut_within_a_few_percent() {
        // exact shares by midpoint integration on a lattice of 1/50 radius
        let fine: Vec<Vec3> = {
            let n = 50;
            let at = |i: usize| -1.0 + (i as f64 + 0.5) / n as f64;
            let mut v = Vec::new();
            for i in 0..2 * n {
                for j in 0..2 * n {
                    for k in 0..2 * n {
                        let p = Vec3::new(at(i), at(j), at(k));
                        if p.norm_squared() <= 1.0 {
                            v.push(p);
                        }
                    }
                }
            }
            v
        };
        let mut rng = Rng(17);
        for (markers, bound) in [(40, 0.07), (112, 0.045), (240, 0.035)] {
            let o = marker_offsets(shells_for(markers));
            for h in [2.0, 1.0, 0.5] {
                let mut worst: f64 = 0.0;
                for _ in 0..8 {
                    let shift = rng.point(&Vec3::zeros(), &Vec3::new(h, h, h));
                    // cells around the sphere, m per axis, counted from the lowest
                    let m = (2.0 / h).ceil() as usize + 2;
                    let low = shift.map(|s| ((s - 1.0) / h).floor());
                    let key = |p: &Vec3| {
                        let c =
                            [0, 1, 2].map(|a| (((p[a] + shift[a]) / h).floor() - low[a]) as usize);
                        (c[0] * m + c[1]) * m + c[2]
                    };
                    let mut share = vec![(0.0, 0.0); m * m * m];
                    for p in &o {
                        share[key(p)].0 += 1.0 / o.len() as f64;
                    }
                    for p in &fine {
                        share[key(p)].1 += 1.0 / fine.len() as f64;
                    }
                    worst = share
                        .iter()
                        .map(|(m, e)| (m - e).abs())
                        .fold(worst, f64::max);
                }
                eprintln!("{markers} markers, cell = {h} radii: worst cell share error {worst:.4}");
                assert!(worst < bound);
            }
        }
    }

    fn random_spheres(
        n: usize,
        lo: Vec3,
        hi: Vec3,
        r_max: f64,
        seed: u64,
    ) -> (Vec<Vec3>, Vec<f64>) {
        let mut rng = Rng(seed);
        let x = (0..n).map(|_| rng.point(&lo, &hi)).collect();
        let r = (0..n).map(|_| r_max * (0.3 + 0.7 * rng.next())).collect();
        (x, r)
    }

    fn relative_loss(solid: &[f64], r: &[f64]) -> f64 {
        let want: f64 = r.iter().map(|&r| sphere_volume(r)).sum();
        (solid.iter().sum::<f64>() / want - 1.0).abs()
    }

    #[test]
    fn random_periodic_packing_conserves_total_solid_volume() {
        // spheres anywhere, some centres outside the box (wrapped), radius up to 1.5 cells
        let g = Grid::new(
            Vec3::zeros(),
            Vec3::new(2.0, 1.0, 1.5),
            [8, 4, 6],
            [true; 3],
        )
        .unwrap();
        let (x, r) = random_spheres(
            2000,
            Vec3::new(-0.5, -0.5, -0.5),
            Vec3::new(2.5, 1.5, 2.0),
            0.37,
            7,
        );
        let mut solid = vec![0.0; g.len()];
        for method in [VoidageMethod::Centre, divided(40), divided(240)] {
            solid_volume(&g, method, &x, &r, &mut solid).unwrap();
            let loss = relative_loss(&solid, &r);
            eprintln!("{method:?}: periodic conservation error {loss:.1e}");
            assert!(loss < 1e-12);
        }
    }

    #[test]
    fn bounded_faces_keep_the_volume_that_crosses_them() {
        let g = Grid::new(
            Vec3::zeros(),
            Vec3::new(1.0, 1.0, 1.0),
            [5, 5, 5],
            [true, false, false],
        )
        .unwrap();
        let (x, r) = random_spheres(
            500,
            Vec3::new(-0.2, -0.2, -0.2),
            Vec3::new(1.2, 1.2, 1.2),
            0.15,
            11,
        );
        let mut solid = vec![0.0; g.len()];
        for method in [VoidageMethod::Centre, divided(112)] {
            solid_volume(&g, method, &x, &r, &mut solid).unwrap();
            let loss = relative_loss(&solid, &r);
            eprintln!("{method:?}: bounded conservation error {loss:.1e}");
            assert!(loss < 1e-12);
        }
    }

    #[test]
    fn bad_input_is_refused_with_its_name() {
        let g = unit_grid(2, [false; 3]);
        let mut solid = vec![0.0; g.len()];
        let x = [Vec3::new(0.5, 0.5, 0.5)];
        let msg = solid_volume(&g, divided(40), &x, &[-1.0], &mut solid)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("particle radius"), "{msg}");
        let nan = [Vec3::new(f64::NAN, 0.5, 0.5)];
        assert!(solid_volume(&g, divided(40), &nan, &[0.1], &mut solid).is_err());
        assert!(solid_volume(&g, divided(40), &x, &[0.1, 0.2], &mut solid).is_err());
        assert!(solid_volume(&g, divided(40), &x, &[0.1], &mut solid[1..]).is_err());
    }

    #[test]
    fn voidage_floor_reports_the_volume_it_drops() {
        let g = unit_grid(2, [false; 3]);
        let v = g.cell_volume();
        let mut solid = vec![0.0; g.len()];
        solid[0] = 0.95 * v; // over the floor's 0.9 by 0.05 V
        solid[1] = 0.5 * v;
        let mut eps = vec![0.0; g.len()];
        let removed = voidage_from_solid(&g, &solid, 0.1, &mut eps).unwrap();
        assert!((removed / v - 0.05).abs() < 1e-12, "{removed}");
        assert_eq!(eps[0], 0.1);
        assert!((eps[1] - 0.5).abs() < 1e-15);
        assert!(eps[2..].iter().all(|&e| e == 1.0));
        solid[0] = 0.2 * v;
        assert_eq!(voidage_from_solid(&g, &solid, 0.1, &mut eps).unwrap(), 0.0);
        for bad in [0.0, 1.0, f64::NAN] {
            let msg = voidage_from_solid(&g, &solid, bad, &mut eps)
                .unwrap_err()
                .to_string();
            assert!(msg.contains("minimum voidage"), "{msg}");
        }
    }

    #[test]
    fn results_do_not_depend_on_the_thread_count() {
        let g = Grid::new(
            Vec3::zeros(),
            Vec3::new(1.0, 1.0, 1.0),
            [40, 40, 40],
            [true, true, false],
        )
        .unwrap();
        let (x, r) = random_spheres(5000, Vec3::zeros(), Vec3::new(1.0, 1.0, 1.0), 0.02, 13);
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut solid = vec![0.0; g.len()];
                solid_volume(&g, divided(112), &x, &r, &mut solid).unwrap();
                smooth(&g, &mut solid, 0.025, &[]).unwrap();
                solid
            })
        };
        let serial = run(1);
        assert!(relative_loss(&serial, &r) < 1e-12);
        assert_eq!(serial, run(4));
        assert_eq!(serial, run(7));
    }
}
