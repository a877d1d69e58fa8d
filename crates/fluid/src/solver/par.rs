//! Deterministic data-parallel helpers. Every reduction is summed over fixed blocks whose
//! bounds depend only on the vector length, then over the blocks in order, so results
//! are bitwise identical for any number of threads (and in the serial path used for
//! small vectors). No helper allocates.

use rayon::prelude::*;

/// Below this many elements, loops run on the calling thread.
pub(crate) const PAR_MIN: usize = 16 * 1024;

/// Most blocks of a reduction (their partial sums live on the stack).
const MAX_BLOCKS: usize = 512;

/// Block length of a reduction over `n` elements (depends on `n` only).
#[inline]
fn block_len(n: usize) -> usize {
    n.div_ceil(MAX_BLOCKS).max(2048)
}

/// `f(start, end)` of every fixed block of `0..n`, in block order (the common part of
/// [`sum_blocks`] and [`max_blocks`]); returns the partials and how many blocks there are.
fn block_partials<F>(n: usize, f: F) -> ([f64; MAX_BLOCKS], usize)
where
    F: Fn(usize, usize) -> f64 + Sync,
{
    let mut part = [0.0f64; MAX_BLOCKS];
    if n == 0 {
        return (part, 0);
    }
    let bl = block_len(n);
    let blocks = n.div_ceil(bl);
    let run = |(b, p): (usize, &mut f64)| *p = f(b * bl, ((b + 1) * bl).min(n));
    if n < PAR_MIN {
        part[..blocks].iter_mut().enumerate().for_each(run);
    } else {
        part[..blocks].par_iter_mut().enumerate().for_each(run);
    }
    (part, blocks)
}

/// Σ over blocks of `f(start, end)`, each block summed by `f` sequentially.
pub(crate) fn sum_blocks<F>(n: usize, f: F) -> f64
where
    F: Fn(usize, usize) -> f64 + Sync,
{
    let (part, blocks) = block_partials(n, f);
    part[..blocks].iter().sum()
}

/// max over blocks of `f(start, end)`.
pub(crate) fn max_blocks<F>(n: usize, f: F) -> f64
where
    F: Fn(usize, usize) -> f64 + Sync,
{
    let (part, blocks) = block_partials(n, f);
    part[..blocks]
        .iter()
        .fold(0.0f64, |m, &v| if v > m || v.is_nan() { v } else { m })
}

/// a · b.
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    debug_assert_eq!(a.len(), b.len());
    sum_blocks(a.len(), |s, e| {
        a[s..e].iter().zip(&b[s..e]).map(|(x, y)| x * y).sum()
    })
}

/// ‖a‖₂.
pub(crate) fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// Runs `f(start, chunk)` over consecutive chunks of `out` of length `chunk` (the last
/// may be shorter), in parallel when `out` is large.
pub(crate) fn for_chunks<T, F>(out: &mut [T], chunk: usize, f: F)
where
    T: Send,
    F: Fn(usize, &mut [T]) + Sync,
{
    let chunk = chunk.max(1);
    if out.len() < PAR_MIN || out.len() <= chunk {
        for (i, c) in out.chunks_mut(chunk).enumerate() {
            f(i * chunk, c);
        }
    } else {
        out.par_chunks_mut(chunk)
            .enumerate()
            .for_each(|(i, c)| f(i * chunk, c));
    }
}

/// Chunk length for element-wise loops over `n` elements.
#[inline]
pub(crate) fn elem_chunk(n: usize) -> usize {
    (n / 64).max(4096)
}

/// y ← y + α x.
pub(crate) fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    let ch = elem_chunk(y.len());
    for_chunks(y, ch, |s, ys| {
        let len = ys.len();
        for (yi, xi) in ys.iter_mut().zip(&x[s..s + len]) {
            *yi += alpha * xi;
        }
    });
}

/// y ← x + β y.
pub(crate) fn xpby(x: &[f64], beta: f64, y: &mut [f64]) {
    let ch = elem_chunk(y.len());
    for_chunks(y, ch, |s, ys| {
        let len = ys.len();
        for (yi, xi) in ys.iter_mut().zip(&x[s..s + len]) {
            *yi = xi + beta * *yi;
        }
    });
}

/// dst ← src.
pub(crate) fn copy(src: &[f64], dst: &mut [f64]) {
    let ch = elem_chunk(dst.len());
    for_chunks(dst, ch, |s, d| d.copy_from_slice(&src[s..s + d.len()]));
}

/// v ← 0.
pub(crate) fn zero(v: &mut [f64]) {
    let ch = elem_chunk(v.len());
    for_chunks(v, ch, |_, d| d.fill(0.0));
}

/// x ← x + α p and r ← r − α q; returns ‖r‖₂² (deterministic blocks).
pub(crate) fn cg_update(alpha: f64, p: &[f64], q: &[f64], x: &mut [f64], r: &mut [f64]) -> f64 {
    let n = x.len();
    {
        let ch = elem_chunk(n);
        for_chunks(x, ch, |s, xs| {
            let len = xs.len();
            for (xi, pi) in xs.iter_mut().zip(&p[s..s + len]) {
                *xi += alpha * pi;
            }
        });
    }
    // r is updated block by block together with its partial sums of squares
    let bl = block_len(n);
    let blocks = n.div_ceil(bl);
    let mut part = [0.0f64; MAX_BLOCKS];
    let run = |((b, pr), rs): ((usize, &mut f64), &mut [f64])| {
        let s = b * bl;
        let mut acc = 0.0;
        let len = rs.len();
        for (ri, qi) in rs.iter_mut().zip(&q[s..s + len]) {
            *ri -= alpha * qi;
            acc += *ri * *ri;
        }
        *pr = acc;
    };
    if n < PAR_MIN {
        part[..blocks]
            .iter_mut()
            .enumerate()
            .zip(r.chunks_mut(bl))
            .for_each(run);
    } else {
        part[..blocks]
            .par_iter_mut()
            .enumerate()
            .zip(r.par_chunks_mut(bl))
            .for_each(run);
    }
    part[..blocks].iter().sum()
}

/// Runs `f(coords, index, element)` over a C-ordered box of `dims` held in `out`, in
/// slabs of planes of the first axis (parallel when large), without divisions per
/// element.
pub(crate) fn for_box<T, F>(dims: [usize; 3], out: &mut [T], f: F)
where
    T: Send,
    F: Fn([usize; 3], usize, &mut T) + Sync,
{
    for_rows(dims, out, |i, j, row| {
        let base = (i * dims[1] + j) * dims[2];
        for (k, v) in row.iter_mut().enumerate() {
            f([i, j, k], base + k, v);
        }
    });
}

/// Runs `f(i, j, row)` over the rows (i, j, ·) of a C-ordered box of `dims` held in
/// `out`, in slabs of planes of the first axis (parallel when large).
pub(crate) fn for_rows<T, F>(dims: [usize; 3], out: &mut [T], f: F)
where
    T: Send,
    F: Fn(usize, usize, &mut [T]) + Sync,
{
    let plane = dims[1] * dims[2];
    if plane == 0 {
        return;
    }
    let ppt = (8192 / plane).max(1);
    for_chunks(out, plane * ppt, |start, chunk| {
        let i0 = start / plane;
        for (pi, pl) in chunk.chunks_mut(plane).enumerate() {
            for (j, row) in pl.chunks_mut(dims[2]).enumerate() {
                f(i0 + pi, j, row);
            }
        }
    });
}

/// Runs `f(i, j, index of (i, j, 0))` over the rows of a C-ordered box of `dims`, in
/// slabs of planes of the first axis (parallel when large); for loops that write several
/// arrays along the row.
pub(crate) fn for_row_starts<F>(dims: [usize; 3], f: F)
where
    F: Fn(usize, usize, usize) + Sync,
{
    let plane = dims[1] * dims[2];
    let n = dims[0] * plane;
    if plane == 0 {
        return;
    }
    let ppt = (8192 / plane).max(1);
    let slab = |s: usize| {
        for i in s * ppt..((s + 1) * ppt).min(dims[0]) {
            for j in 0..dims[1] {
                f(i, j, (i * dims[1] + j) * dims[2]);
            }
        }
    };
    let slabs = dims[0].div_ceil(ppt);
    if n < PAR_MIN || slabs == 1 {
        (0..slabs).for_each(slab);
    } else {
        (0..slabs).into_par_iter().for_each(slab);
    }
}

/// A raw pointer that may be shared between threads, for in-place sweeps whose threads
/// write disjoint elements and read only elements nobody writes in the same sweep.
#[derive(Clone, Copy)]
pub(crate) struct SharedMut(pub(crate) *mut f64);

impl SharedMut {
    /// Writes `v` at `i`.
    ///
    /// # Safety
    /// `i` is in bounds of the array the pointer came from, and no other thread reads or
    /// writes element `i` concurrently.
    #[inline(always)]
    pub(crate) unsafe fn write(self, i: usize, v: f64) {
        // SAFETY: guaranteed by the caller.
        unsafe { *self.0.add(i) = v }
    }
}

// SAFETY: used only by sweeps that write disjoint sets of elements and read elements
// that no thread writes during the same sweep (see `Stencil::rb_sweep`).
unsafe impl Send for SharedMut {}
unsafe impl Sync for SharedMut {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reductions_do_not_depend_on_threads() {
        let n = 300_001;
        let a: Vec<f64> = (0..n)
            .map(|i| ((i * 7919) % 1000) as f64 * 1e-3 - 0.4)
            .collect();
        let b: Vec<f64> = (0..n)
            .map(|i| ((i * 104_729) % 997) as f64 * 1e-2)
            .collect();
        let run = |t: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .unwrap()
                .install(|| (dot(&a, &b), norm(&a)))
        };
        let one = run(1);
        assert_eq!(one, run(2));
        assert_eq!(one, run(5));
        let exact: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        assert!((one.0 - exact).abs() < 1e-9 * exact.abs());
    }
}
