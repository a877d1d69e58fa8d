//! The Morton (Z-order) ordering of particles, for memory locality: a permutation along
//! the Z curve of their cells (ties by index, so it is deterministic) and its
//! application to the SoA arrays.

use rayon::prelude::*;

use super::PARALLEL_THRESHOLD;
use super::grid::Axis;
use crate::Vec3;
use crate::domain::Domain;

/// Spreads the low 21 bits of `v` to every third bit.
#[inline]
pub(super) fn spread3(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | (x << 32)) & 0x1f_0000_0000_ffff;
    x = (x | (x << 16)) & 0x1f_0000_ff00_00ff;
    x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
    x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
    x = (x | (x << 2)) & 0x1249_2492_4924_9249;
    x
}

/// A permutation ordering particles along a Morton (Z-order) curve of their cells (edge
/// `cell`, m; ties by index), for memory locality. `order[k]` is the old index of the
/// particle that goes to place k (apply it with [`apply_permutation`]); rebuild the
/// neighbour list afterwards. Periodic coordinates are wrapped, others clamped to the box.
/// At most 2²¹ cells per axis; a non-positive or non-finite `cell` means the finest grid.
pub fn morton_order(domain: &Domain, positions: &[Vec3], cell: f64) -> Vec<u32> {
    let mut keys = Vec::new();
    let mut order = Vec::new();
    morton_order_into(domain, positions, cell, &mut keys, &mut order);
    order
}

/// [`morton_order`] into caller buffers (`keys` is scratch): no allocation once grown.
pub fn morton_order_into(
    domain: &Domain,
    positions: &[Vec3],
    cell: f64,
    keys: &mut Vec<(u64, u32)>,
    order: &mut Vec<u32>,
) {
    const MAX: usize = 1 << 21;
    let lengths = domain.lengths();
    let axes: [Axis; 3] = std::array::from_fn(|k| {
        let l = lengths[k];
        let n = if cell.is_finite() && cell > 0.0 && l.is_finite() && l > 0.0 {
            ((l / cell).floor() as usize).clamp(1, MAX)
        } else {
            MAX
        };
        Axis {
            n,
            inv_h: n as f64 / l,
            len: l,
            half: 0.5 * l,
            periodic: domain.periodic[k] && l.is_finite() && l > 0.0,
            brute: false,
        }
    });
    let lo = domain.lo;
    let key = |(i, x): (usize, &Vec3)| {
        let c: [usize; 3] = std::array::from_fn(|k| axes[k].locate(x[k], lo[k]).1);
        let code = spread3(c[0] as u64) | (spread3(c[1] as u64) << 1) | (spread3(c[2] as u64) << 2);
        (code, i as u32)
    };
    keys.clear();
    order.clear();
    if positions.len() >= PARALLEL_THRESHOLD && rayon::current_num_threads() > 1 {
        keys.par_extend(positions.par_iter().enumerate().map(key));
        keys.par_sort_unstable();
    } else {
        keys.extend(positions.iter().enumerate().map(key));
        keys.sort_unstable();
    }
    order.extend(keys.iter().map(|&(_, i)| i));
}

/// Reorders `data` so that `data_new[k] = data_old[order[k]]`; `scratch` is swapped in
/// (no allocation once grown). Panics if `order` has an index out of range.
pub fn apply_permutation<T: Copy>(order: &[u32], data: &mut Vec<T>, scratch: &mut Vec<T>) {
    scratch.clear();
    scratch.extend(order.iter().map(|&k| data[k as usize]));
    std::mem::swap(data, scratch);
}
