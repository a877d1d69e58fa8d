//! Geometric multigrid V-cycle for the symmetric 7-point operators of [`Stencil`], used as
//! the preconditioner of conjugate gradients (pressure Poisson, implicit momentum).
//!
//! - Coarsening: cells are aggregated 2 × 2 × 2 (an axis of length 1 is not coarsened; an
//!   odd length leaves a last aggregate of one layer) down to at most [`COARSEST`] cells.
//! - Coarse operator: the aggregation (piecewise-constant) Galerkin product with every
//!   link divided by the coarsening ratio along its axis, which is what re-discretising
//!   the operator on the coarse grid gives for a uniform Laplacian (links ∝ area/distance)
//!   and keeps mass-like terms (∝ volume) summed. Variable coefficients (the pressure
//!   weights ε²/(ρα) of porous and drag-laden cells), solid cells (inactive rows) and
//!   periodic axes carry over unchanged.
//! - Smoother: red–black Gauss–Seidel, red then black before the coarse correction and
//!   black then red after it, so the V-cycle is a symmetric positive definite linear
//!   operator (a valid CG preconditioner). A level with a periodic axis of odd length
//!   (where red–black colouring breaks) uses damped Jacobi instead. Both are
//!   deterministic for any thread count.
//! - Storage order: on a thin box (innermost axis shorter than 16 cells, another at least
//!   twice as long) the levels hold the box with the longest axis innermost
//!   ([`AxisOrder`]), so the sweeps run along long rows; a V-cycle gathers its right-hand
//!   side into that order and scatters the correction back.
//! - The coarse levels and the factorisation are rebuilt by the first V-cycle after the
//!   system operator changed ([`Multigrid::rebuild`] only finalises it), so a system
//!   preconditioned by its diagonal never builds them.
//! - Coarsest level: dense Cholesky. A singular coarsest operator (a pure-Neumann
//!   pressure: no outlet, periodic or closed box) is made definite on each floating
//!   component by adding (d̄/m) 1 1ᵀ, which leaves its action on the range unchanged.

use super::order::AxisOrder;
use super::par::{self, for_chunks};
use super::stencil::Stencil;

/// Coarsening stops at or below this many cells.
pub(crate) const COARSEST: usize = 128;

/// Damping of the Jacobi smoother on levels where red–black colouring is not valid.
const JACOBI_OMEGA: f64 = 0.7;

struct Level {
    op: Stencil,
    x: Vec<f64>,
    b: Vec<f64>,
    r: Vec<f64>,
    /// Coarsening ratio to the next level, per axis (1 or 2).
    ratio: [usize; 3],
}

/// Dense Cholesky factor of the coarsest operator restricted to its active cells.
#[derive(Default)]
struct Dense {
    active: Vec<usize>,
    pos: Vec<usize>,
    l: Vec<f64>,
    m: usize,
    y: Vec<f64>,
    comp: Vec<usize>,
    stack: Vec<usize>,
}

/// A V-cycle multigrid hierarchy. Level 0 is the system operator itself, or, on a thin
/// box, its copy in the storage order of [`AxisOrder`] (`system` then holds the operator
/// in C order).
pub(crate) struct Multigrid {
    levels: Vec<Level>,
    dense: Dense,
    order: AxisOrder,
    system: Option<Stencil>,
    /// Whether the levels below the system operator are out of date (rebuilt by the next
    /// V-cycle: a system preconditioned by its diagonal never needs them).
    stale: bool,
    /// Smoothing sweeps before and after the coarse correction.
    pub sweeps: usize,
}

impl Multigrid {
    /// A hierarchy for operators of shape `dims` (coefficients zero until assembled
    /// through [`Multigrid::fine_mut`] and [`Multigrid::rebuild`]).
    pub fn new(dims: [usize; 3], periodic: [bool; 3], sweeps: usize) -> Self {
        let order = AxisOrder::for_box(dims);
        let system = (!order.is_identity()).then(|| Stencil::zeros(dims, periodic));
        let periodic = order.storage(periodic);
        let mut levels = Vec::new();
        let mut d = order.storage_dims();
        loop {
            let n = d[0] * d[1] * d[2];
            let ratio = [0, 1, 2].map(|a| if d[a] >= 2 { 2 } else { 1 });
            let last = n <= COARSEST || ratio == [1, 1, 1];
            levels.push(Level {
                op: Stencil::zeros(d, periodic),
                x: vec![0.0; n],
                b: vec![0.0; n],
                r: vec![0.0; n],
                ratio: if last { [1, 1, 1] } else { ratio },
            });
            if last {
                break;
            }
            d = [0, 1, 2].map(|a| d[a].div_ceil(ratio[a]));
        }
        let m = levels.last().map_or(0, |l| l.op.len());
        let dense = Dense {
            active: Vec::with_capacity(m),
            pos: vec![usize::MAX; m],
            l: vec![0.0; m * m],
            m: 0,
            y: vec![0.0; m],
            comp: vec![usize::MAX; m],
            stack: Vec::with_capacity(m),
        };
        Self {
            levels,
            dense,
            order,
            system,
            stale: true,
            sweeps,
        }
    }

    /// The fine (system) operator, in C order.
    pub fn fine(&self) -> &Stencil {
        self.system.as_ref().unwrap_or(&self.levels[0].op)
    }

    /// The fine operator, for assembly; call [`Multigrid::rebuild`] afterwards.
    pub fn fine_mut(&mut self) -> &mut Stencil {
        self.system.as_mut().unwrap_or(&mut self.levels[0].op)
    }

    /// Number of levels.
    #[cfg(test)]
    pub fn depth(&self) -> usize {
        self.levels.len()
    }

    /// Finalises the fine operator; the coarse levels and the coarsest factorisation are
    /// rebuilt by the next V-cycle ([`Multigrid::apply`]), without allocation.
    pub fn rebuild(&mut self) {
        match &mut self.system {
            Some(sys) => sys.finalize(),
            None => self.levels[0].op.finalize(),
        }
        self.stale = true;
    }

    /// Rebuilds the V-cycle's levels from the finalised system operator.
    fn build_levels(&mut self) {
        if let Some(sys) = &self.system {
            self.order.copy_operator(sys, &mut self.levels[0].op);
        }
        for l in 0..self.levels.len() - 1 {
            let (f, c) = self.levels.split_at_mut(l + 1);
            let fine = &f[l];
            coarsen(&fine.op, fine.ratio, &mut c[0].op);
            c[0].op.finalize();
        }
        let last = &self.levels[self.levels.len() - 1].op;
        self.dense.factor(last);
        self.stale = false;
    }

    /// z ← M⁻¹ r, one V-cycle.
    pub fn apply(&mut self, r: &[f64], z: &mut [f64]) {
        if self.stale {
            self.build_levels();
        }
        let nl = self.levels.len();
        if self.order.is_identity() {
            par::copy(r, &mut self.levels[0].b);
        } else {
            self.order.gather(r, &mut self.levels[0].b);
        }
        if nl == 1 {
            let lv = &mut self.levels[0];
            self.dense.solve(&lv.b, &mut lv.x);
            self.output(z);
            return;
        }
        par::zero(&mut self.levels[0].x);
        for l in 0..nl - 1 {
            let (f, c) = self.levels.split_at_mut(l + 1);
            let lv = &mut f[l];
            smooth(&lv.op, &lv.b, &mut lv.x, &mut lv.r, self.sweeps, true);
            lv.op.residual(&lv.b, &lv.x, &mut lv.r);
            restrict(&lv.op, lv.ratio, &lv.r, &c[0].op, &mut c[0].b);
            par::zero(&mut c[0].x);
        }
        {
            let lv = &mut self.levels[nl - 1];
            self.dense.solve(&lv.b, &mut lv.x);
        }
        for l in (0..nl - 1).rev() {
            let (f, c) = self.levels.split_at_mut(l + 1);
            let lv = &mut f[l];
            prolong(&lv.op, lv.ratio, &c[0].x, &c[0].op, &mut lv.x);
            smooth(&lv.op, &lv.b, &mut lv.x, &mut lv.r, self.sweeps, false);
        }
        self.output(z);
    }

    /// z ← the finest level's x, in C order.
    fn output(&self, z: &mut [f64]) {
        if self.order.is_identity() {
            par::copy(&self.levels[0].x, z);
        } else {
            self.order.scatter(&self.levels[0].x, z);
        }
    }
}

/// `sweeps` symmetric smoothing sweeps: red–black (pre) or black–red (post).
fn smooth(op: &Stencil, b: &[f64], x: &mut [f64], r: &mut [f64], sweeps: usize, pre: bool) {
    for _ in 0..sweeps {
        if op.rb_ok {
            let (first, second) = if pre { (0, 1) } else { (1, 0) };
            op.rb_sweep(b, x, first);
            op.rb_sweep(b, x, second);
        } else {
            op.jacobi_sweep(b, x, r, JACOBI_OMEGA);
        }
    }
}

/// Child range [lo, hi) along an axis of fine length `n` of coarse coordinate `c`.
#[inline]
fn children(c: usize, ratio: usize, n: usize) -> (usize, usize) {
    (c * ratio, (c * ratio + ratio).min(n))
}

/// Builds the coarse operator's links, extra and bcd from the fine operator.
fn coarsen(fine: &Stencil, ratio: [usize; 3], coarse: &mut Stencil) {
    let [f0, f1, f2] = fine.dims;
    let [_, c1, c2] = coarse.dims;
    let cplane = c1 * c2;
    let chunk = cplane.max(1) * (4096 / cplane.max(1)).max(1);
    let scale_bcd = if ratio.iter().any(|&r| r > 1) {
        0.5
    } else {
        1.0
    };
    let fidx = |i: usize, j: usize, k: usize| (i * f1 + j) * f2 + k;
    let cper = coarse.periodic;
    // extra and bcd: sums over each aggregate's children
    let aggregate = |field: &[f64], scale: f64, out: &mut [f64]| {
        for_chunks(out, chunk, |start, out| {
            for (o, v) in out.iter_mut().enumerate() {
                let c = start + o;
                let (ci, cj, ck) = (c / cplane, (c / c2) % c1, c % c2);
                let (i0, i1) = children(ci, ratio[0], f0);
                let (j0, j1) = children(cj, ratio[1], f1);
                let (k0, k1) = children(ck, ratio[2], f2);
                let mut s = 0.0;
                for i in i0..i1 {
                    for j in j0..j1 {
                        for k in k0..k1 {
                            s += field[fidx(i, j, k)];
                        }
                    }
                }
                *v = s * scale;
            }
        });
    };
    aggregate(&fine.extra, 1.0, &mut coarse.extra);
    aggregate(&fine.bcd, scale_bcd, &mut coarse.bcd);
    // links: the fine links leaving the top layer of each aggregate along the axis
    for a in 0..3 {
        let inv = 1.0 / ratio[a] as f64;
        let flink = &fine.link[a];
        for_chunks(&mut coarse.link[a], chunk, |start, out| {
            for (o, v) in out.iter_mut().enumerate() {
                let c = start + o;
                let cc = [c / cplane, (c / c2) % c1, c % c2];
                if Stencil::up(cc[a], coarse.dims[a], cper[a]).is_none() {
                    *v = 0.0;
                    continue;
                }
                let mut r = [
                    children(cc[0], ratio[0], f0),
                    children(cc[1], ratio[1], f1),
                    children(cc[2], ratio[2], f2),
                ];
                r[a] = (r[a].1 - 1, r[a].1);
                let mut s = 0.0;
                for i in r[0].0..r[0].1 {
                    for j in r[1].0..r[1].1 {
                        for k in r[2].0..r[2].1 {
                            s += flink[fidx(i, j, k)];
                        }
                    }
                }
                *v = s * inv;
            }
        });
    }
}

/// Coarse right-hand side: the sum of the fine residuals of each aggregate.
fn restrict(fine: &Stencil, ratio: [usize; 3], r: &[f64], coarse: &Stencil, b: &mut [f64]) {
    let [f0, f1, f2] = fine.dims;
    let [_, c1, c2] = coarse.dims;
    let cplane = c1 * c2;
    if cplane == 0 {
        return;
    }
    let chunk = cplane * (4096 / cplane).max(1);
    for_chunks(b, chunk, |start, out| {
        let ci0 = start / cplane;
        for (pi, cp) in out.chunks_mut(cplane).enumerate() {
            let (i0, i1) = children(ci0 + pi, ratio[0], f0);
            for (cj, orow) in cp.chunks_mut(c2).enumerate() {
                let (j0, j1) = children(cj, ratio[1], f1);
                orow.fill(0.0);
                for i in i0..i1 {
                    for j in j0..j1 {
                        let base = (i * f1 + j) * f2;
                        let fr = &r[base..base + f2];
                        if ratio[2] == 2 {
                            let pairs = fr.chunks_exact(2);
                            let odd = pairs.remainder();
                            for (o, p) in orow.iter_mut().zip(pairs) {
                                *o += p[0];
                                *o += p[1];
                            }
                            if let (Some(o), [v]) = (orow.last_mut(), odd) {
                                *o += v;
                            }
                        } else {
                            for (o, v) in orow.iter_mut().zip(fr) {
                                *o += v;
                            }
                        }
                    }
                }
            }
        }
    });
}

/// x ← x + P x_c (piecewise constant), on active fine cells.
fn prolong(fine: &Stencil, ratio: [usize; 3], xc: &[f64], coarse: &Stencil, x: &mut [f64]) {
    let [_, f1, f2] = fine.dims;
    let [_, c1, c2] = coarse.dims;
    let fplane = f1 * f2;
    if fplane == 0 {
        return;
    }
    let inv = &fine.inv_diag;
    let chunk = fplane * (8192 / fplane).max(1);
    for_chunks(x, chunk, |start, xs| {
        let i0 = start / fplane;
        for (pi, xp) in xs.chunks_mut(fplane).enumerate() {
            let ci = (i0 + pi) / ratio[0];
            for (j, xr) in xp.chunks_mut(f2).enumerate() {
                let base = start + pi * fplane + j * f2;
                let cb = (ci * c1 + j / ratio[1]) * c2;
                let (xcr, ir) = (&xc[cb..cb + c2], &inv[base..base + f2]);
                if ratio[2] == 2 {
                    for (k, (v, d)) in xr.iter_mut().zip(ir).enumerate() {
                        if *d > 0.0 {
                            *v += xcr[k >> 1];
                        }
                    }
                } else {
                    for ((v, d), c) in xr.iter_mut().zip(ir).zip(xcr) {
                        if *d > 0.0 {
                            *v += c;
                        }
                    }
                }
            }
        }
    });
}

impl Dense {
    /// Factors the (regularised) operator on its active cells.
    fn factor(&mut self, op: &Stencil) {
        let n = op.len();
        self.active.clear();
        for c in 0..n {
            self.pos[c] = usize::MAX;
            if op.diag[c] > 0.0 {
                self.pos[c] = self.active.len();
                self.active.push(c);
            }
        }
        let m = self.active.len();
        self.m = m;
        let a = &mut self.l[..m * m];
        a.fill(0.0);
        let [n0, n1, n2] = op.dims;
        for (ri, &c) in self.active.iter().enumerate() {
            a[ri * m + ri] = op.diag[c];
            let (i, j, k) = (c / (n1 * n2), (c / n2) % n1, c % n2);
            let ups = [
                Stencil::up(i, n0, op.periodic[0]).map(|q| op.index(q, j, k)),
                Stencil::up(j, n1, op.periodic[1]).map(|q| op.index(i, q, k)),
                Stencil::up(k, n2, op.periodic[2]).map(|q| op.index(i, j, q)),
            ];
            for (ax, nb) in ups.into_iter().enumerate() {
                if let Some(d) = nb {
                    let l = op.link[ax][c];
                    let rj = self.pos[d];
                    if l != 0.0 && rj != usize::MAX {
                        a[ri * m + rj] -= l;
                        a[rj * m + ri] -= l;
                    }
                }
            }
        }
        // floating components: connected sets without any mass or Dirichlet term
        for v in self.comp.iter_mut() {
            *v = usize::MAX;
        }
        let mut ncomp = 0;
        for start in 0..m {
            if self.comp[start] != usize::MAX {
                continue;
            }
            self.stack.clear();
            self.stack.push(start);
            self.comp[start] = ncomp;
            let (mut anchored, mut dsum, mut count) = (0.0, 0.0, 0usize);
            while let Some(ri) = self.stack.pop() {
                let c = self.active[ri];
                anchored += op.extra[c] + op.bcd[c];
                dsum += op.diag[c];
                count += 1;
                for rj in 0..m {
                    if rj != ri && a[ri * m + rj] != 0.0 && self.comp[rj] == usize::MAX {
                        self.comp[rj] = ncomp;
                        self.stack.push(rj);
                    }
                }
            }
            if anchored <= 1e-13 * dsum {
                let add = dsum / count as f64 / count as f64;
                for ri in 0..m {
                    if self.comp[ri] != ncomp {
                        continue;
                    }
                    for rj in 0..m {
                        if self.comp[rj] == ncomp {
                            a[ri * m + rj] += add;
                        }
                    }
                }
            }
            ncomp += 1;
        }
        // Cholesky, lower triangle in place
        for j in 0..m {
            let mut d = a[j * m + j];
            for k in 0..j {
                d -= a[j * m + k] * a[j * m + k];
            }
            let d = if d > 0.0 {
                d.sqrt()
            } else {
                (a[j * m + j].abs().max(1e-300)).sqrt() * 1e-8
            };
            a[j * m + j] = d;
            for i in j + 1..m {
                let mut s = a[i * m + j];
                for k in 0..j {
                    s -= a[i * m + k] * a[j * m + k];
                }
                a[i * m + j] = s / d;
            }
        }
    }

    /// x ← A⁻¹ b on the active cells (inactive ones set to 0).
    fn solve(&mut self, b: &[f64], x: &mut [f64]) {
        let m = self.m;
        let l = &self.l[..m * m];
        let y = &mut self.y[..m];
        for i in 0..m {
            let mut s = b[self.active[i]];
            for k in 0..i {
                s -= l[i * m + k] * y[k];
            }
            y[i] = s / l[i * m + i];
        }
        for i in (0..m).rev() {
            let mut s = y[i];
            for k in i + 1..m {
                s -= l[k * m + i] * y[k];
            }
            y[i] = s / l[i * m + i];
        }
        x.fill(0.0);
        for i in 0..m {
            x[self.active[i]] = y[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::cg::{CgWork, Floating, Precond, pcg};
    use super::*;

    /// 3-D Poisson operator (unit links) with Dirichlet ends along x, or none.
    fn poisson(dims: [usize; 3], periodic: [bool; 3], dirichlet: bool) -> Multigrid {
        let mut mg = Multigrid::new(dims, periodic, 2);
        let op = mg.fine_mut();
        for i in 0..dims[0] {
            for j in 0..dims[1] {
                for k in 0..dims[2] {
                    let c = op.index(i, j, k);
                    let q = [i, j, k];
                    for a in 0..3 {
                        op.link[a][c] = if Stencil::up(q[a], dims[a], periodic[a]).is_some() {
                            1.0
                        } else {
                            0.0
                        };
                    }
                    op.bcd[c] = if dirichlet && (i == 0 || i + 1 == dims[0]) {
                        2.0
                    } else {
                        0.0
                    };
                }
            }
        }
        mg.rebuild();
        mg
    }

    #[test]
    fn multigrid_pcg_converges_independently_of_the_grid() {
        for (dims, periodic) in [
            ([16, 16, 16], [false; 3]),
            ([64, 64, 64], [false; 3]),
            ([33, 20, 7], [true, false, true]),
        ] {
            let mut mg = poisson(dims, periodic, true);
            let n = dims.iter().product();
            let b: Vec<f64> = (0..n).map(|c| ((c * 37) % 11) as f64 - 5.0).collect();
            let mut x = vec![0.0; n];
            let mut w = CgWork::new(n);
            let out = pcg(
                &mut mg,
                &b,
                &mut x,
                &mut w,
                1e-10,
                0.0,
                100,
                Precond::Multigrid,
                None,
                &|| "test".into(),
            )
            .unwrap();
            eprintln!(
                "{dims:?}: {} levels, {} iterations",
                mg.depth(),
                out.iterations
            );
            assert!(out.iterations <= 20, "{}", out.iterations);
            let mut r = vec![0.0; n];
            let rr = mg.fine().residual(&b, &x, &mut r);
            assert!(rr.sqrt() <= 1e-9 * crate::solver::par::norm(&b));
        }
    }

    #[test]
    fn pure_neumann_system_is_solved_on_its_range() {
        let dims = [12, 10, 8];
        let mut mg = poisson(dims, [true, false, false], false);
        let n: usize = dims.iter().product();
        let mut b: Vec<f64> = (0..n).map(|c| ((c * 13) % 7) as f64).collect();
        let mut fl = Floating::new(vec![0; n], 1);
        fl.project(&mut b);
        let mut x = vec![0.0; n];
        let mut w = CgWork::new(n);
        let out = pcg(
            &mut mg,
            &b,
            &mut x,
            &mut w,
            1e-10,
            0.0,
            100,
            Precond::Multigrid,
            Some(&mut fl),
            &|| "t".into(),
        )
        .unwrap();
        assert!(out.iterations <= 25, "{}", out.iterations);
        let mut r = vec![0.0; n];
        let rr = mg.fine().residual(&b, &x, &mut r);
        assert!(rr.sqrt() <= 1e-9 * crate::solver::par::norm(&b));
    }
}
