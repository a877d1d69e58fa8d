//! Tabulated surface force F(D) and energy W(D) of one pair kind, the form the DEM pair
//! loop evaluates (SPEC §2, cut-off; DESIGN: colloid laws precomputed into tables).
//!
//! The law is sampled on [D_min, D_max] at nodes uniform in u = ln D, where both the
//! power laws (van der Waals) and the exponentials (double layer, acid–base) vary
//! smoothly, and interpolated by cubic Hermite polynomials in u. Node derivatives:
//! dW/du = −D F(D) exactly (from the law's force), dF/du by a difference of step 1e-5 in
//! u at build time (central inside, one-sided second order at both ends, so the law is
//! never sampled outside [D_min, D_max] — in particular not across the clamp at D_min).
//!
//! Outside the table, as in [`super::Combined`]: below D_min the force is held at F(D_min)
//! and the energy continues linearly; beyond the cut-off D_max force and energy are 0.
//! The stored energy is shifted, W_table(D) = W(D) − W(D_max), so that it is continuous at
//! the cut-off and consistent with a zero force beyond it; [`ForceTable::energy_offset`]
//! gives the shift W(D_max).

use super::SurfaceForce;
use crate::error::{Check, Error, Result};

/// Step in u = ln D of the build-time difference for dF/du: truncation ~1e-11 and
/// rounding ~1e-11 relative for the laws of SPEC §2.
const DERIVATIVE_STEP: f64 = 1e-5;
/// Largest number of nodes accepted (32 MiB of table).
const MAX_NODES: usize = 1 << 20;
/// Upper end of the cut-off scan, m.
const SCAN_LIMIT: f64 = 10e-6;
/// Scan points per decade of D in [`ForceTable::with_cutoff`] (cut-off found to 2.3 %).
const SCAN_PER_DECADE: f64 = 100.0;

/// One node: value and derivative (per unit of the normalised coordinate, i.e. d/du
/// times the node spacing) of the force and of the shifted energy.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Node {
    force: f64,
    force_slope: f64,
    energy: f64,
    energy_slope: f64,
}

/// Cubic Hermite interpolation on the unit interval, `t` in [0, 1].
#[inline]
fn hermite(p0: f64, m0: f64, p1: f64, m1: f64, t: f64) -> f64 {
    let t2 = t * t;
    let t3 = t2 * t;
    (2.0 * t3 - 3.0 * t2 + 1.0) * p0
        + (t3 - 2.0 * t2 + t) * m0
        + (3.0 * t2 - 2.0 * t3) * p1
        + (t3 - t2) * m1
}

/// dF/du at u = ln D, never sampling outside [D_min, D_max] (`first`/`last` node).
fn force_slope(law: &dyn SurfaceForce, u: f64, first: bool, last: bool) -> f64 {
    let e = DERIVATIVE_STEP;
    let f = |du: f64| law.force((u + du).exp());
    if first {
        (-3.0 * f(0.0) + 4.0 * f(e) - f(2.0 * e)) / (2.0 * e)
    } else if last {
        (3.0 * f(0.0) - 4.0 * f(-e) + f(-2.0 * e)) / (2.0 * e)
    } else {
        (f(e) - f(-e)) / (2.0 * e)
    }
}

/// A surface-force law tabulated for fast, allocation-free evaluation.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceTable {
    d_min: f64,
    d_max: f64,
    ln_d_min: f64,
    /// 1 / node spacing in u.
    inv_step: f64,
    nodes: Vec<Node>,
    energy_offset: f64,
    max_relative_error: f64,
    max_relative_energy_error: f64,
}

impl ForceTable {
    /// Tabulates `law` on [`d_min`, `d_max`] (0 < d_min < d_max, m) with `nodes` nodes
    /// (2 to 2²⁰) uniform in ln D, and measures the interpolation error at the midpoints.
    /// Fails if the law is not finite somewhere on the table.
    pub fn new(law: &dyn SurfaceForce, d_min: f64, d_max: f64, nodes: usize) -> Result<Self> {
        let d_min = Check::new("table minimum separation", "m", d_min).positive()?;
        let d_max = Check::new("table cut-off", "m", d_max).positive()?;
        if d_max <= d_min {
            return Err(Error::OutOfRange {
                parameter: "table cut-off".into(),
                unit: "m",
                value: d_max,
                valid: format!("> the table minimum separation ({d_min:e} m)"),
            });
        }
        Check::new("table nodes", "1", nodes as f64).within(2.0, MAX_NODES as f64)?;
        let ln_d_min = d_min.ln();
        let intervals = (nodes - 1) as f64;
        let step = (d_max.ln() - ln_d_min) / intervals;
        let energy_offset = law.energy(d_max);
        let not_finite = |d: f64| Error::Invalid {
            parameter: "force table".into(),
            reason: format!("the law is not finite at D = {d:e} m"),
        };
        if !energy_offset.is_finite() {
            return Err(not_finite(d_max));
        }
        // The end nodes are exactly d_min and d_max (the held force below d_min is F(d_min)).
        let separation = |i: usize| match i {
            0 => d_min,
            _ if i + 1 == nodes => d_max,
            _ => (ln_d_min + i as f64 * step).exp(),
        };
        let mut table_nodes = Vec::with_capacity(nodes);
        for i in 0..nodes {
            let d = separation(i);
            let force = law.force(d);
            let slope = force_slope(law, d.ln(), i == 0, i + 1 == nodes);
            let energy = law.energy(d) - energy_offset;
            if !(force.is_finite() && slope.is_finite() && energy.is_finite()) {
                return Err(not_finite(d));
            }
            table_nodes.push(Node {
                force,
                force_slope: slope * step,
                energy,
                energy_slope: -d * force * step,
            });
        }
        let mut table = Self {
            d_min,
            d_max,
            ln_d_min,
            inv_step: 1.0 / step,
            nodes: table_nodes,
            energy_offset,
            max_relative_error: 0.0,
            max_relative_energy_error: 0.0,
        };
        table.measure_error(law, step);
        Ok(table)
    }

    /// Tabulates `law` from `d_min` (0 < d_min < 10 µm) up to the cut-off found by
    /// scanning D log-spaced (100 points per decade) from d_min to 10 µm: the cut-off is
    /// the first scan point beyond which every scanned |F| < `relative` · max|F| (0 <
    /// relative < 1, e.g. 1e-6), at most 10 µm. Fails if the force is zero on the whole
    /// scan.
    pub fn with_cutoff(
        law: &dyn SurfaceForce,
        d_min: f64,
        relative: f64,
        nodes: usize,
    ) -> Result<Self> {
        let d_min =
            Check::new("table minimum separation", "m", d_min).between_open(0.0, SCAN_LIMIT)?;
        let relative =
            Check::new("relative cut-off force", "1", relative).between_open(0.0, 1.0)?;
        let decades = (SCAN_LIMIT / d_min).log10();
        let points = (SCAN_PER_DECADE * decades).ceil() as usize + 1;
        let scan: Vec<(f64, f64)> = (0..points)
            .map(|k| {
                let d = d_min * (SCAN_LIMIT / d_min).powf(k as f64 / (points - 1) as f64);
                (d, law.force(d).abs())
            })
            .collect();
        let max_force = scan.iter().map(|&(_, f)| f).fold(0.0, f64::max);
        if !(max_force.is_finite() && max_force > 0.0) {
            return Err(Error::Invalid {
                parameter: "force table".into(),
                reason: format!(
                    "the force is zero or not finite on {d_min:e} m to {SCAN_LIMIT:e} m"
                ),
            });
        }
        let threshold = relative * max_force;
        let last_above = scan.iter().rposition(|&(_, f)| f >= threshold).unwrap_or(0);
        let cutoff = scan[(last_above + 1).min(points - 1)].0;
        Self::new(law, d_min, cutoff, nodes)
    }

    /// Max |F_table − F| / max|F| and the same for the shifted energy, over the nodes and
    /// the midpoints between them.
    fn measure_error(&mut self, law: &dyn SurfaceForce, step: f64) {
        let (mut f_scale, mut w_scale, mut f_err, mut w_err) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for node in &self.nodes {
            f_scale = f_scale.max(node.force.abs());
            w_scale = w_scale.max(node.energy.abs());
        }
        for i in 0..self.nodes.len() - 1 {
            let d = (self.ln_d_min + (i as f64 + 0.5) * step).exp();
            let (f, w) = (law.force(d), law.energy(d) - self.energy_offset);
            f_scale = f_scale.max(f.abs());
            w_scale = w_scale.max(w.abs());
            f_err = f_err.max((self.force(d) - f).abs());
            w_err = w_err.max((self.energy(d) - w).abs());
        }
        self.max_relative_error = if f_scale > 0.0 { f_err / f_scale } else { 0.0 };
        self.max_relative_energy_error = if w_scale > 0.0 { w_err / w_scale } else { 0.0 };
    }

    /// Interval index and position t in [0, 1] within it, for d_min < d ≤ d_max.
    #[inline]
    fn locate(&self, d: f64) -> (usize, f64) {
        let s = (d.ln() - self.ln_d_min) * self.inv_step;
        let i = (s as usize).min(self.nodes.len() - 2);
        (i, s - i as f64)
    }

    /// Tabulated force at `d` (N, positive = repulsive): F(D_min) below D_min, 0 beyond
    /// the cut-off.
    #[inline]
    pub fn force(&self, d: f64) -> f64 {
        if d <= self.d_min {
            return self.nodes[0].force;
        }
        if d > self.d_max {
            return 0.0;
        }
        let (i, t) = self.locate(d);
        let (a, b) = (&self.nodes[i], &self.nodes[i + 1]);
        hermite(a.force, a.force_slope, b.force, b.force_slope, t)
    }

    /// Tabulated energy W(D) − W(D_max) at `d` (J): continued linearly below D_min, 0
    /// beyond the cut-off.
    #[inline]
    pub fn energy(&self, d: f64) -> f64 {
        if d <= self.d_min {
            let first = &self.nodes[0];
            return first.energy + first.force * (self.d_min - d);
        }
        if d > self.d_max {
            return 0.0;
        }
        let (i, t) = self.locate(d);
        let (a, b) = (&self.nodes[i], &self.nodes[i + 1]);
        hermite(a.energy, a.energy_slope, b.energy, b.energy_slope, t)
    }

    /// Lower end D_min of the table, m.
    pub fn d_min(&self) -> f64 {
        self.d_min
    }

    /// Cut-off D_max beyond which force and energy are 0, m.
    pub fn cutoff(&self) -> f64 {
        self.d_max
    }

    /// The law's energy at the cut-off, W(D_max), subtracted from the stored energy, J.
    pub fn energy_offset(&self) -> f64 {
        self.energy_offset
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Max |F_table − F_exact| / max|F_exact| measured at build time on the midpoints
    /// between nodes (where Hermite interpolation errs most).
    pub fn max_relative_error(&self) -> f64 {
        self.max_relative_error
    }

    /// The same measure for the shifted energy W − W(D_max).
    pub fn max_relative_energy_error(&self) -> f64 {
        self.max_relative_energy_error
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::colloid::edl::DoubleLayer;
    use crate::colloid::vdw::{HamakerForm, VanDerWaals};
    use crate::colloid::{Combined, Family, PairGeometry};

    const D_MIN: f64 = 0.158e-9;

    /// DLVO of 4.2 µm polystyrene (a = 2.1 µm) in 100 mM salt at 20 °C (SPEC §4):
    /// A = 1.4e-20 J, ψ = −37 mV, κ⁻¹ = 0.96 nm, εr = 80.09; it has a primary minimum,
    /// a barrier and a secondary minimum.
    fn dlvo(geometry: PairGeometry) -> Combined {
        let vdw = VanDerWaals::new(1.4e-20, geometry, HamakerForm::Full).unwrap();
        let edl = DoubleLayer::new(-0.037, -0.037, 0.96e-9, 80.09, 293.15, geometry).unwrap();
        Combined::new(D_MIN)
            .unwrap()
            .with(Family::Vdw, Box::new(vdw), 1.0)
            .with(Family::Edl, Box::new(edl), 1.0)
    }

    fn geometries() -> [PairGeometry; 2] {
        [
            PairGeometry::sphere_sphere(2.1e-6, 2.1e-6).unwrap(),
            PairGeometry::sphere_plate(2.1e-6).unwrap(),
        ]
    }

    /// Max |F_table − F| / max|F| on 20 000 points per decade, off the build grid.
    fn dense_error(table: &ForceTable, law: &dyn SurfaceForce) -> f64 {
        let (lo, hi) = (table.d_min().ln(), table.cutoff().ln());
        let n = (20_000.0 * (hi - lo) / std::f64::consts::LN_10) as usize;
        let (mut err, mut scale) = (0.0f64, 0.0f64);
        for k in 0..=n {
            let d = (lo + (hi - lo) * (k as f64 + 0.37) / (n as f64 + 1.0)).exp();
            err = err.max((table.force(d) - law.force(d)).abs());
            scale = scale.max(law.force(d).abs());
        }
        err / scale
    }

    #[test]
    fn dlvo_case_has_barrier_and_secondary_minimum() {
        // The test premise: F < 0 at contact, > 0 beyond the barrier, < 0 beyond the
        // secondary minimum (positions found by scanning; around 0.5 nm and 4–5 nm).
        for g in geometries() {
            let law = dlvo(g);
            assert!(law.force(D_MIN) < 0.0);
            assert!(law.force(1.5e-9) > 0.0, "{g:?}");
            assert!(law.force(8e-9) < 0.0, "{g:?}");
        }
    }

    #[test]
    fn dlvo_table_error_bound() {
        // Measured with 1024 nodes (cut-off 0.156 µm pp, 0.163 µm pw, i.e. a node spacing
        // of 0.0068 in ln D): force 9.5e-11 (pp) and 9.8e-11 (pw) of max|F|, energy
        // 1.5e-11; with 256 nodes 2.4e-8, with 64 nodes 6e-6. The bound 1e-9 leaves a
        // factor 10 for other libm versions; the error falls as h⁴ (cubic Hermite), and
        // 16 nodes (1.3e-3) must be far worse, so the measure is not vacuous.
        for g in geometries() {
            let law = dlvo(g);
            let table = ForceTable::with_cutoff(&law, D_MIN, 1e-6, 1024).unwrap();
            let err = table.max_relative_error();
            assert!(err < 1e-9, "{g:?}: {err:e}");
            let energy_err = table.max_relative_energy_error();
            assert!(energy_err < 1e-10, "{g:?}: {energy_err:e}");
            // Off-grid points agree with the build-time measure (midpoints are the worst).
            let dense = dense_error(&table, &law);
            assert!(
                dense <= 1.01 * err,
                "{g:?}: dense {dense:e} vs midpoints {err:e}"
            );
            // Fourth order: 4× the spacing, 256× the error (within 20 %).
            let quarter = ForceTable::new(&law, D_MIN, table.cutoff(), 256).unwrap();
            let order = quarter.max_relative_error() / err;
            assert!((200.0..310.0).contains(&order), "{g:?}: ratio {order}");
            let coarse = ForceTable::new(&law, D_MIN, table.cutoff(), 16).unwrap();
            assert!(
                coarse.max_relative_error() > 1e-4,
                "{:e}",
                coarse.max_relative_error()
            );
        }
    }

    #[test]
    fn cutoff_is_where_force_falls_below_the_fraction() {
        for g in geometries() {
            let law = dlvo(g);
            let table = ForceTable::with_cutoff(&law, D_MIN, 1e-6, 256).unwrap();
            let max = law.force(D_MIN).abs();
            let cut = table.cutoff();
            // Van der Waals dominates the tail: |F| ∝ 1/D² (pp) reaches 1e-6 of max
            // near 1000 D_min ≈ 0.1–0.2 µm.
            assert!(cut > 5e-8 && cut < 5e-7, "{cut:e}");
            assert!(law.force(cut).abs() < 1e-6 * max);
            assert!(law.force(cut / 1.05).abs() >= 1e-6 * max);
            assert_eq!(table.force(cut * 1.0001), 0.0);
            assert_eq!(table.energy(cut * 1.0001), 0.0);
        }
    }

    #[test]
    fn values_at_nodes_and_outside_the_table() {
        let law = dlvo(geometries()[1]);
        let table = ForceTable::new(&law, D_MIN, 1e-7, 512).unwrap();
        // Nodes are exact (up to rounding of t).
        for d in [D_MIN * 1.000_000_01, table.cutoff()] {
            assert!((table.force(d) - law.force(d)).abs() <= 1e-7 * law.force(D_MIN).abs());
        }
        // Below D_min: held force, linear energy, like Combined.
        let f0 = law.force(D_MIN);
        for d in [0.1e-9, -1e-9] {
            assert_eq!(table.force(d), f0);
            let expected = law.energy(D_MIN) - table.energy_offset() + f0 * (D_MIN - d);
            assert!((table.energy(d) - expected).abs() <= 1e-12 * expected.abs());
            assert!(
                (table.energy(d) + table.energy_offset() - law.energy(d)).abs()
                    <= 1e-9 * law.energy(d).abs()
            );
        }
        // The shifted energy vanishes at the cut-off: continuous with 0 beyond.
        assert!(table.energy(table.cutoff()).abs() <= 1e-12 * law.energy(D_MIN).abs());
        assert_eq!(table.node_count(), 512);
    }

    #[test]
    fn invalid_inputs_name_the_parameter() {
        let law = dlvo(geometries()[0]);
        let msg = ForceTable::new(&law, 0.0, 1e-7, 64)
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("table minimum separation") && msg.contains("> 0 m"),
            "{msg}"
        );
        let msg = ForceTable::new(&law, 1e-9, 1e-9, 64)
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("table cut-off") && msg.contains("minimum separation (1e-9 m)"),
            "{msg}"
        );
        let msg = ForceTable::new(&law, 1e-9, 1e-7, 1)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("table nodes"), "{msg}");
        let msg = ForceTable::with_cutoff(&law, D_MIN, 0.0, 64)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("relative cut-off force"), "{msg}");
        let zero = Combined::new(D_MIN).unwrap();
        let msg = ForceTable::with_cutoff(&zero, D_MIN, 1e-6, 64)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("force table") && msg.contains("zero"), "{msg}");
        // A law that is not finite on the table is refused: unclamped van der Waals at a
        // subnormal D, where D² underflows to 0.
        let vdw = VanDerWaals::new(1e-20, geometries()[1], HamakerForm::Derjaguin).unwrap();
        let msg = ForceTable::new(&vdw, 1e-320, 1e-7, 64)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("not finite"), "{msg}");
    }
}
