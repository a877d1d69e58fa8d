//! Self-induced velocity correction of the two-way coupling (SPEC §5 "Coupling").
//!
//! A particle's drag is deposited onto the cells around it, so the fluid velocity
//! interpolated back to it holds its own disturbance u_s, and a drag law fed with it
//! under-predicts the slip: a particle of d = h/2.4 settles 10–50 % too fast, one of
//! d = h twice too fast (the point-particle error of Horwitz & Mani, J. Comput. Phys.
//! 318, 85 (2016); Evrard, Denner & van Wachem, J. Comput. Phys. X 8, 100078 (2020)).
//! Here u_s is the response of *our* discrete operator to the particle's own force:
//!
//! ```text
//! u_s = g(x, K_bg) f,    f = β (u_p − u_und)   (the force the particle puts into the fluid)
//! ```
//!
//! and the drag law is fed the undisturbed velocity u_und = u_seen − u_s. Solving for the
//! force gives the drag law's coefficient magnified,
//!
//! ```text
//! F = β (u_und − u_p) = β_eff (u_seen − u_p),   β_eff = β / (1 − β g),
//! ```
//!
//! which is deposited like any coefficient (semi-implicit, equal and opposite).
//!
//! # The mobility g of the grid
//! g is the lattice Green's function of the steady, Brinkman-screened MAC Stokes
//! operator `η∇²u − ∇p − K_bg u + f = 0`, `∇·u = 0`, taken from trilinear deposition
//! (with the conservative smoothing S if set: (1 − λ²∇²_h)⁻¹, or the explicit scheme's
//! (1 + (λ²/N)∇²_h)^N, [`SmoothingScheme::symbol`]) through the cell-to-face
//! averaging to the solve and back through the face-to-cell averaging, smoothing and
//! trilinear interpolation at the same point. On an infinite lattice of cells h_a it is
//! diagonal (the trilinear weights factor per axis, so the odd off-diagonal parts
//! cancel); we use its isotropic part (the mean of the three diagonal entries, which
//! differ by up to ±10 % off the cell centre), so β_eff does not depend on the slip's
//! direction and the particles get exactly the force that was deposited. With
//! `t_a` the fractional position between cell centres along axis a, the pair weights
//! `c(0) = (1 − t)² + t²` and `c(±1) = 2t(1 − t)` combine the lattice values:
//!
//! ```text
//! g(t, K) = Σ_{Δ ∈ {0,1}³} Π_a c_{Δ_a}(t_a) · Ĝ(Δ; K)
//! Ĝ(Δ; K) = 1/(3V) Σ_{k ≠ 0} Σ_a (1 − σ_a²/|σ|²) cos²(k_a h_a/2) S(k)² Π_b cos(k_b Δ_b)
//!                              / (η|σ|² + K)  + c₀(K)
//! σ_a = 2 sin(k_a h_a/2)/h_a,   S(k) = 1/(1 + λ²|σ|²)
//! ```
//!
//! summed over the wavenumbers of a periodic box of volume V ≈ (48 h_max)³ (a periodic
//! axis of the real grid shorter than that keeps its own length: its images are real).
//! The k = 0 cell of the Riemann sum is replaced by Hasimoto's (1959) periodic-image
//! correction c₀(0) = 2.8373/(6π η L), scaled for K > 0 by the ratio of the screened to
//! the unscreened integral over a sphere of the same k-volume, so g is the free-space
//! value (tested: the box size changes it by < 0.5 %).
//!
//! # Screening by the other particles
//! In a suspension the other particles' implicit exchange K (kg m⁻³ s⁻¹) damps every
//! disturbance over the Brinkman length √(η/K): the self-induced velocity of a particle in
//! a dense cell is small, and a uniform bed has none (its cell fields are uniform). So g is
//! tabulated against K and evaluated at the background K_bg = K(x) − β Q(t)/V_cell: the
//! interpolated exchange field of the raw drag coefficients minus the particle's own
//! share (Q the double-filtered self weight of the deposition, Σ_c w_c (S w)_c).
//!
//! # Validity
//! β g must stay below 1: it reaches 0.5 for a Stokes particle at d = h/2.4 sitting on a
//! cell centre without smoothing, and 1.2 at d = h. A smoothing length λ ≥ h halves g; the
//! coupling refuses β g > [`MAX_BETA_G`] (the particle is then too large for the cells).

use std::f64::consts::PI;

use colloidem_core::error::{Check, Result};

use crate::grid::Grid;
use crate::smoothing::SmoothingScheme;

/// Largest accepted β g (β_eff = 5 β there).
pub const MAX_BETA_G: f64 = 0.8;

/// Cells of the mobility's periodic box along the axis of the largest spacing.
const BOX_CELLS: usize = 48;

/// Hasimoto's constant of the simple cubic array: U = F/(6πηa) (1 − 2.8373 a/L + …).
const HASIMOTO: f64 = 2.837_297;

/// Background exchange coefficients of the table, relative to η/h_min²: 0 and
/// 10^-3 … 10^4 in geometric steps.
const TABLE_DECADES: (f64, f64) = (-3.0, 4.0);
const TABLE_ENTRIES: usize = 36;

/// The tabulated mobility of one grid (module docs).
#[derive(Clone, Debug)]
pub struct SelfInduced {
    /// Background exchange coefficients K_j, kg m⁻³ s⁻¹ (K_0 = 0, then geometric).
    k: Vec<f64>,
    /// Ĝ(Δ; K_j) per pattern Δ = (Δx, Δy, Δz) ∈ {0,1}³ at index 4Δx + 2Δy + Δz, s/kg.
    g: Vec<[f64; 8]>,
    /// Q(Δ), the smoothing's self weight per pattern (1 at Δ = 0 without smoothing).
    q: [f64; 8],
}

impl SelfInduced {
    /// The mobility of `grid` for a fluid of viscosity `viscosity` (Pa s) with the
    /// coupling's smoothing length (m, None: off) and scheme.
    pub fn new(
        grid: &Grid,
        viscosity: f64,
        smoothing: Option<f64>,
        scheme: SmoothingScheme,
    ) -> Result<Self> {
        Self::with_box(grid, viscosity, smoothing, scheme, BOX_CELLS)
    }

    /// As [`SelfInduced::new`] with `box_cells` cells along the coarsest axis.
    fn with_box(
        grid: &Grid,
        viscosity: f64,
        smoothing: Option<f64>,
        scheme: SmoothingScheme,
        box_cells: usize,
    ) -> Result<Self> {
        let eta = Check::new("viscosity", "Pa s", viscosity).positive()?;
        let h = grid.spacing();
        let h = [h.x, h.y, h.z];
        let hmax = h.iter().cloned().fold(0.0, f64::max);
        let hmin = h.iter().cloned().fold(f64::INFINITY, f64::min);
        let n: [usize; 3] = [0, 1, 2].map(|a| {
            let want = ((box_cells as f64 * hmax / h[a]).round() as usize).max(2);
            if grid.periodic[a] {
                want.min(grid.cells[a])
            } else {
                want
            }
        });
        let volume: f64 = (0..3).map(|a| n[a] as f64 * h[a]).product();
        let side = volume.cbrt();
        let mut k = vec![0.0];
        let (lo, hi) = TABLE_DECADES;
        for j in 0..TABLE_ENTRIES - 1 {
            let e = lo + (hi - lo) * j as f64 / (TABLE_ENTRIES - 2) as f64;
            k.push(eta / (hmin * hmin) * 10f64.powf(e));
        }
        let mut g = vec![[0.0; 8]; k.len()];
        let mut q = [0.0; 8];
        // the summand is even in every k_a: sum m_a = 0 … n_a/2 with multiplicities
        let half = n.map(|m| m / 2);
        let mult = |m: usize, len: usize| if m == 0 || 2 * m == len { 1.0 } else { 2.0 };
        for mx in 0..=half[0] {
            for my in 0..=half[1] {
                for mz in 0..=half[2] {
                    let m = [mx, my, mz];
                    let weight = mult(mx, n[0]) * mult(my, n[1]) * mult(mz, n[2]);
                    let kk = [0, 1, 2].map(|a| 2.0 * PI * m[a] as f64 / n[a] as f64);
                    let sigma2 = [0, 1, 2].map(|a| (2.0 * (0.5 * kk[a]).sin() / h[a]).powi(2));
                    let lam: f64 = sigma2.iter().sum();
                    let s = smoothing.map_or(1.0, |l| scheme.symbol(l, h, lam));
                    let mut pattern = [0.0; 8];
                    for (p, v) in pattern.iter_mut().enumerate() {
                        *v = weight
                            * (0..3)
                                .map(|a| {
                                    if p >> (2 - a) & 1 == 1 {
                                        kk[a].cos()
                                    } else {
                                        1.0
                                    }
                                })
                                .product::<f64>();
                    }
                    for p in 0..8 {
                        q[p] += s * pattern[p];
                    }
                    if m == [0, 0, 0] {
                        continue;
                    }
                    // Σ_a P_aa cos²(k_a h_a/2), times S² for deposition and interpolation
                    let trace: f64 = (0..3)
                        .map(|a| (1.0 - sigma2[a] / lam) * (0.5 * kk[a]).cos().powi(2))
                        .sum::<f64>()
                        * s
                        * s
                        / 3.0;
                    for (row, &kj) in g.iter_mut().zip(&k) {
                        let f = trace / (eta * lam + kj);
                        for p in 0..8 {
                            row[p] += f * pattern[p];
                        }
                    }
                }
            }
        }
        let cells = (n[0] * n[1] * n[2]) as f64;
        q.iter_mut().for_each(|v| *v /= cells);
        let k0 = (6.0 * PI * PI).cbrt() / side;
        let sphere = |kj: f64| {
            if kj == 0.0 {
                k0
            } else {
                let r = (kj / eta).sqrt();
                k0 - r * (k0 / r).atan()
            }
        };
        for (row, &kj) in g.iter_mut().zip(&k) {
            let c0 = HASIMOTO / (6.0 * PI * eta * side) * sphere(kj) / sphere(0.0);
            for v in row.iter_mut() {
                *v = *v / volume + c0;
            }
        }
        Ok(Self { k, g, q })
    }

    /// The particle's own share Q(t) = Σ_c w_c (S w)_c of the exchange field interpolated
    /// at its position (dimensionless; Σ_c w_c² without smoothing), `t` the fractional
    /// positions between the cell centres of its stencil.
    pub fn own_weight(&self, t: [f64; 3]) -> f64 {
        combine(&self.q, t)
    }

    /// The isotropic mobility g (s/kg) at fractional position `t` in a background
    /// exchange `k_bg` (kg m⁻³ s⁻¹, ≥ 0): linear in K up to the first positive table
    /// entry, linear in ln K between entries, ∝ 1/K beyond the last (the local Brinkman
    /// limit).
    pub fn mobility(&self, t: [f64; 3], k_bg: f64) -> f64 {
        let n = self.k.len();
        if k_bg <= 0.0 {
            return combine(&self.g[0], t);
        }
        if k_bg >= self.k[n - 1] {
            return combine(&self.g[n - 1], t) * self.k[n - 1] / k_bg;
        }
        let j = self.k.partition_point(|&x| x <= k_bg) - 1;
        let s = if j == 0 {
            k_bg / self.k[1]
        } else {
            (k_bg / self.k[j]).ln() / (self.k[j + 1] / self.k[j]).ln()
        };
        (1.0 - s) * combine(&self.g[j], t) + s * combine(&self.g[j + 1], t)
    }

    /// The corrected coefficient β_eff = β/(1 − β g) of a raw drag coefficient `beta`
    /// (N s/m) at `t` in the background `k_bg`, and β g.
    pub fn corrected(&self, beta: f64, t: [f64; 3], k_bg: f64) -> (f64, f64) {
        let bg = beta * self.mobility(t, k_bg);
        (beta / (1.0 - bg.min(MAX_BETA_G)), bg)
    }
}

/// Σ_Δ Π_a c_{Δ_a}(t_a) v(Δ), c(0) = (1 − t)² + t², c(1) = 2t(1 − t).
fn combine(v: &[f64; 8], t: [f64; 3]) -> f64 {
    let c = t.map(|x| [(1.0 - x) * (1.0 - x) + x * x, 2.0 * x * (1.0 - x)]);
    let mut sum = 0.0;
    for (p, value) in v.iter().enumerate() {
        sum += c[0][p >> 2 & 1] * c[1][p >> 1 & 1] * c[2][p & 1] * value;
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;
    use colloidem_core::Vec3;

    fn cubic(h: f64, n: usize, periodic: bool) -> Grid {
        Grid::new(
            Vec3::zeros(),
            Vec3::new(h, h, h) * n as f64,
            [n; 3],
            [periodic; 3],
        )
        .unwrap()
    }

    /// The mobility is the free-space value: doubling the periodic box changes it by
    /// < 0.5 % (the Hasimoto term removes the images' O(1/L) part; what is left is
    /// O(1/L³)).
    #[test]
    fn mobility_does_not_depend_on_the_box() {
        let g = cubic(1e-6, 8, false);
        for smoothing in [None, Some(1e-6)] {
            let a =
                SelfInduced::with_box(&g, 1e-3, smoothing, SmoothingScheme::Implicit, 24).unwrap();
            let b =
                SelfInduced::with_box(&g, 1e-3, smoothing, SmoothingScheme::Implicit, 48).unwrap();
            for t in [[0.0; 3], [0.5; 3], [0.25, 0.1, 0.4]] {
                let (x, y) = (a.mobility(t, 0.0), b.mobility(t, 0.0));
                assert!(
                    (x / y - 1.0).abs() < 5e-3,
                    "{smoothing:?} {t:?}: {x:e} {y:e}"
                );
            }
        }
    }

    /// Hand-checked limits: without smoothing the self weight is Σ w² (1 at a centre,
    /// 1/8 at a corner); with smoothing the weights still sum to one over a translation
    /// (Σ_Δ Q(Δ) · multiplicity = 1, the smoothing being conservative); the mobility of a
    /// cell centre (h = 1 µm, η = 1 mPa s) is the lattice value 0.1264/(η h) of an
    /// independent FFT evaluation; the screening lowers it monotonically and as 1/K.
    #[test]
    fn weights_and_mobility_limits() {
        let h = 1e-6;
        let eta = 1e-3;
        let s =
            SelfInduced::new(&cubic(h, 8, false), eta, None, SmoothingScheme::Implicit).unwrap();
        assert!((s.own_weight([0.0; 3]) - 1.0).abs() < 1e-12);
        assert!((s.own_weight([0.5; 3]) - 0.125).abs() < 1e-12);
        let smooth =
            SelfInduced::new(&cubic(h, 8, false), eta, Some(h), SmoothingScheme::Implicit).unwrap();
        assert!(smooth.own_weight([0.0; 3]) < 0.5);
        // 1/(η h) units: the reference 0.12637 is the N = 32 lattice sum plus Hasimoto
        let g0 = s.mobility([0.0; 3], 0.0) * eta * h;
        assert!((g0 - 0.1264).abs() < 0.002, "{g0}");
        let mut last = f64::INFINITY;
        for e in [-4.0, -2.0, 0.0, 2.0, 4.0, 6.0] {
            let k = eta / (h * h) * 10f64.powf(e);
            let g = s.mobility([0.3, 0.6, 0.1], k);
            assert!(g < last && g > 0.0, "K = {k:e}: {g:e}");
            last = g;
        }
        let big = eta / (h * h) * 1e5;
        let ratio = s.mobility([0.0; 3], 2.0 * big) / s.mobility([0.0; 3], big);
        assert!((ratio - 0.5).abs() < 1e-12);
    }

    /// β_eff = β/(1 − βg), and β g is capped at MAX_BETA_G.
    #[test]
    fn corrected_coefficient() {
        let h = 1e-6;
        let s =
            SelfInduced::new(&cubic(h, 8, false), 1e-3, None, SmoothingScheme::Implicit).unwrap();
        let t = [0.2, 0.7, 0.4];
        let beta = 3.0 * PI * 1e-3 * 0.4e-6;
        let (b, bg) = s.corrected(beta, t, 0.0);
        assert!((bg - beta * s.mobility(t, 0.0)).abs() < 1e-15);
        assert!((b - beta / (1.0 - bg)).abs() < 1e-12 * b);
        let (b, bg) = s.corrected(100.0 * beta, t, 0.0);
        assert!(bg > MAX_BETA_G);
        assert!((b - 500.0 * beta).abs() < 1e-9 * b);
    }
}
