//! The scheduling of the pair loop of [`super::compute`]: the blocks of the parallel loop
//! ([`force_block`]), the task tree that runs them ([`in_tasks`], over the states
//! [`CrossState`] and [`BlockState`] cut at block boundaries), the pairs across blocks
//! ([`pairs_across_blocks`], [`Crossing`]), the sweep of one block ([`evaluate_block`])
//! and the prefetch of far partners' data.
//!
//! Invariant: every particle sums its contributions in one fixed order — its pairs in
//! ascending partner index (partners below it, then above it), then its walls one by one,
//! then its weight — whatever the blocks and the thread count, so that the forces are
//! bit-identical on any number of threads; a pair across blocks is evaluated once into its
//! slot and added where the serial sweep would have met it.

use super::springs::{KeyedSpring, SpringSlots};
use super::wall_cache::WallClearance;
use super::{
    ForceContext, History, Near, PairOutput, ParticleOutput, Row, Tally, pair_forces,
    wall_and_body_forces,
};
use crate::Vec3;
use crate::lubricated_pairs::PairWriters;
use crate::particles::ParticleSet;

/// Rows ahead of the sweep whose partners' data [`prefetch`] asks for: while particle i's
/// pairs are evaluated, the positions, velocities, angular velocities, radii, ids,
/// forces, torques and tallies of particle i + 4's partners are fetched. Most partners
/// are near in index (Morton order), but some lie across a boundary of the curve: with
/// 200k particles their data no longer stays in cache, and those loads were the hottest
/// instructions of the loop (one thread, ns per particle-step at 10k / 200k: 157 / 230
/// before, 161 / 175 after).
const AHEAD: usize = 4;

/// Index distance within which a partner's data is taken to be in cache already (the
/// sweep's recent rows and their partners: 64 particles hold about 10 kB of the arrays
/// [`prefetch`] would fetch), so that only the partners farther along the curve are
/// prefetched, and a row without any costs one comparison. A trade measured in paired
/// runs (`benches/paired_runs.sh`): 256 gave 7 % fewer instructions than prefetching every
/// partner on the 10k bed, but 2.6 % more time at 200k, where nearer partners miss too;
/// 64 against 256: 4–5 % less time at 200k (eight rounds), 1.3 % more instructions and
/// no measurable time at 10k.
const NEAR_INDEX: usize = 64;

/// Asks the cache for element `k` of `slice` (no effect on any value; nothing when `k`
/// is out of bounds or on other architectures).
#[inline(always)]
fn prefetch<T>(slice: &[T], k: usize) {
    #[cfg(target_arch = "x86_64")]
    if let Some(x) = slice.get(k) {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        // SAFETY: a prefetch has no architectural effect and never faults; the address is
        // that of an element in bounds.
        unsafe { _mm_prefetch::<_MM_HINT_T0>((x as *const T).cast::<i8>()) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (slice, k);
}

/// Granularity of the blocks of the parallel pair loop ([`force_block`]).
const CHUNK: usize = 256;

/// Fewest particles per block of the parallel pair loop ([`force_block`]).
pub const FORCE_BLOCK: usize = 1024;

const _: () = assert!(FORCE_BLOCK % CHUNK == 0);

/// Particles per block of the parallel pair loop over `n` particles on `threads` threads
/// (see [`super::compute`]): a pair whose two particles lie in the same block of consecutive
/// indices is evaluated and scattered by the task of that block; only a pair across
/// blocks goes through its slot, at the cost of a second pass. One block per thread
/// (a multiple of `CHUNK`, at least [`FORCE_BLOCK`]) leaves the fewest such pairs: on the
/// 10k bed in Morton order 16.5 / 12.3 / 2.9 % of the contact pairs cross blocks of
/// 1024 / 2048 / 5120 (`bench_bed` prints the shares), and on 2 threads blocks of 5120
/// ran at 9.8–10.4e6 particle-steps/s against 8.6–9.6e6 for 1024 and 8.5–9.7e6 for 2560
/// (`benches/compare_liggghts.sh`). The result does not depend on the block: every particle sums
/// its contributions in the same order whatever the blocks (see [`super::compute`]).
pub fn force_block(n: usize, threads: usize) -> usize {
    n.div_ceil(threads.max(1))
        .div_ceil(CHUNK)
        .saturating_mul(CHUNK)
        .max(FORCE_BLOCK)
}

/// The mutable state of a range of particles and of their pair slots (the half list's,
/// which follow the particles in index order), cut in two for two tasks.
pub(super) trait Split: Sized + Send {
    /// The state of the first `particles` particles, whose pairs fill the first `slots`
    /// slots, and that of the rest.
    fn split_at(self, particles: usize, slots: usize) -> (Self, Self);
}

/// Runs `leaf` on ranges of `lo..hi` that start at multiples of `grain` and hold at most
/// `grain` particles (`lo` a multiple of it), each with its part of `state`, as a tree of
/// rayon tasks, and folds the results with `combine` (slot offsets `half`).
pub(super) fn in_tasks<S: Split, R: Send>(
    (lo, hi): (usize, usize),
    grain: usize,
    half: &[u32],
    state: S,
    leaf: &(impl Fn((usize, usize), S) -> R + Sync),
    combine: fn(R, R) -> R,
) -> R {
    if hi - lo <= grain {
        return leaf((lo, hi), state);
    }
    let mid = lo + ((hi - lo) / 2).div_ceil(grain) * grain;
    let (first, second) = state.split_at(mid - lo, (half[mid] - half[lo]) as usize);
    let (a, b) = rayon::join(
        || in_tasks((lo, mid), grain, half, first, leaf, combine),
        || in_tasks((mid, hi), grain, half, second, leaf, combine),
    );
    combine(a, b)
}

/// What the first phase of the parallel loop writes: springs, results and in-range flags
/// of the pair slots, and the particles' outputs.
pub(super) struct CrossState<'a> {
    pub(super) xi: SpringSlots<'a>,
    pub(super) slots: &'a mut [PairOutput],
    pub(super) active: &'a mut [bool],
    pub(super) outputs: &'a mut [ParticleOutput],
}

impl Split for CrossState<'_> {
    fn split_at(self, particles: usize, slots: usize) -> (Self, Self) {
        let Self {
            xi,
            slots: results,
            active,
            outputs,
        } = self;
        let (xi, xi_rest) = xi.split_at(slots);
        let (results, results_rest) = results.split_at_mut(slots);
        let (active, active_rest) = active.split_at_mut(slots);
        let (outputs, outputs_rest) = outputs.split_at_mut(particles);
        (
            Self {
                xi,
                slots: results,
                active,
                outputs,
            },
            Self {
                xi: xi_rest,
                slots: results_rest,
                active: active_rest,
                outputs: outputs_rest,
            },
        )
    }
}

/// What the evaluation of a block writes: forces, torques, contact tallies, outputs,
/// wall springs and lubricated pairs of its particles, and the springs of their pair
/// slots.
pub(super) struct BlockState<'a> {
    pub(super) f: &'a mut [Vec3],
    pub(super) t: &'a mut [Vec3],
    pub(super) tally: &'a mut [Tally],
    pub(super) outputs: &'a mut [ParticleOutput],
    pub(super) walls: &'a mut [Vec<History>],
    pub(super) xi: SpringSlots<'a>,
    pub(super) lubricated: PairWriters<'a>,
}

impl Split for BlockState<'_> {
    fn split_at(self, particles: usize, slots: usize) -> (Self, Self) {
        let Self {
            f,
            t,
            tally,
            outputs,
            walls,
            xi,
            lubricated,
        } = self;
        let (f, f_rest) = f.split_at_mut(particles);
        let (t, t_rest) = t.split_at_mut(particles);
        let (tally, tally_rest) = tally.split_at_mut(particles);
        let (outputs, outputs_rest) = outputs.split_at_mut(particles);
        let (walls, walls_rest) = walls.split_at_mut(particles);
        let (xi, xi_rest) = xi.split_at(slots);
        let (lubricated, lubricated_rest) = lubricated.split_at(particles);
        (
            Self {
                f,
                t,
                tally,
                outputs,
                walls,
                xi,
                lubricated,
            },
            Self {
                f: f_rest,
                t: t_rest,
                tally: tally_rest,
                outputs: outputs_rest,
                walls: walls_rest,
                xi: xi_rest,
                lubricated: lubricated_rest,
            },
        )
    }
}

/// The pairs across blocks of `block` particles, as the first phase of the parallel loop
/// left them: result and in-range flag per pair slot (valid for those pairs only).
#[derive(Clone, Copy)]
pub(super) struct Crossing<'a> {
    pub(super) block: usize,
    pub(super) slots: &'a [PairOutput],
    pub(super) active: &'a [bool],
}

/// Where the partners of particle `i` in a later block of `block` particles than its own
/// begin in its upper list `upper` (ascending); None when it has none (most particles:
/// tested first on the last entry alone).
#[inline(always)]
fn later_partners(i: usize, upper: &[u32], block: usize) -> Option<usize> {
    let block_end = (i / block + 1) * block;
    let last = *upper.last()? as usize;
    (last >= block_end).then(|| upper.partition_point(|&j| (j as usize) < block_end))
}

/// First phase of the parallel loop, on the particles `lo..hi` (their slots and outputs in
/// `state`): each pair whose partner lies in a later block of `block` particles into its
/// slot, and its lubricated pair into the owner's [`ParticleOutput`]`::later` (emptied
/// first; untouched for a particle without such partners).
pub(super) fn pairs_across_blocks(
    (lo, hi): (usize, usize),
    mut state: CrossState<'_>,
    p: &ParticleSet,
    (ctx, near): (&ForceContext<'_>, &Near),
    pending: Option<&[KeyedSpring]>,
    block: usize,
) {
    let half = ctx.neighbors.half_offsets();
    let base = half[lo] as usize;
    for (i, out) in (lo..hi).zip(state.outputs.iter_mut()) {
        let upper = ctx.neighbors.upper_neighbors(i);
        let Some(inside) = later_partners(i, upper, block) else {
            continue;
        };
        // not dirtying the cache line of an empty list (contact-only runs)
        if !out.later.is_empty() {
            out.later.clear();
        }
        let first = half[i] as usize - base;
        let row = Row::new(i, p, ctx);
        for (k, &j) in upper.iter().enumerate().skip(inside) {
            let s = first + k;
            let pair = pair_forces(
                (&row, j as usize),
                p,
                (ctx, near),
                state.xi.slot(s),
                pending,
                &mut out.later,
            );
            state.active[s] = pair.is_some();
            if let Some(po) = pair {
                state.slots[s] = po;
            }
        }
    }
}

/// Evaluates the block of particles `lo..hi` (its state in `state`): sweeping them in
/// index order, each pair within the block is evaluated and scattered to both partners;
/// a pair across blocks is taken from `crossing` — before the block's own pairs for a
/// partner in an earlier block (whose owner comes first in index order), after them for a
/// partner in a later one. Then each particle's walls and weight. `crossing` None: the
/// serial loop, the block being every particle. Returns the largest
/// [`ParticleOutput::max_overlap_ratio`] of the block.
pub(super) fn evaluate_block(
    (lo, hi): (usize, usize),
    state: BlockState<'_>,
    p: &ParticleSet,
    (ctx, near): (&ForceContext<'_>, &Near),
    (pending, crossing): (Option<&[KeyedSpring]>, Option<Crossing<'_>>),
    clearance: &WallClearance,
) -> f64 {
    let half = ctx.neighbors.half_offsets();
    let base = half[lo] as usize;
    let BlockState {
        f,
        t,
        tally,
        outputs,
        walls,
        mut xi,
        lubricated,
    } = state;
    let mut lubricated = lubricated.group();
    for (k, i) in (lo..hi).enumerate() {
        let (mut force, mut torque, mut count) = (Vec3::zeros(), Vec3::zeros(), Tally::default());
        if let Some(c) = crossing {
            let (lower, lower_slots) = ctx.neighbors.lower_neighbors(i);
            for (_, &s) in lower
                .iter()
                .zip(lower_slots)
                .take_while(|&(&j, _)| (j as usize) < lo)
            {
                let s = s as usize;
                if c.active[s] {
                    let po = &c.slots[s];
                    force -= po.force;
                    torque += po.torque_second;
                    count.record(po.overlap);
                }
            }
        }
        f[k] = force;
        t[k] = torque;
        tally[k] = count;
    }
    let mut worst = 0.0f64;
    for (k, i) in (lo..hi).enumerate() {
        let upper = ctx.neighbors.upper_neighbors(i);
        let start = lubricated.start();
        // a block's partners in later blocks are in `crossing`, and the first phase left
        // their lubricated pairs in `later` (`hi` is the block's end, or n: no partner)
        let later = crossing.and_then(|c| Some((c, later_partners(i, upper, c.block)?)));
        let inside = later.map_or(upper.len(), |(_, inside)| inside);
        let first = half[i] as usize - base;
        if i + AHEAD < hi {
            // ascending: the far partners last, most rows have none
            let ahead = ctx.neighbors.upper_neighbors(i + AHEAD);
            for &j in ahead
                .iter()
                .rev()
                .take_while(|&&j| j as usize > i + AHEAD + NEAR_INDEX)
            {
                let j = j as usize;
                prefetch(&p.x, j);
                prefetch(&p.v, j);
                prefetch(&p.w, j);
                prefetch(&p.radius, j);
                prefetch(&p.id, j);
                prefetch(f, j - lo);
                prefetch(t, j - lo);
                prefetch(tally, j - lo);
            }
        }
        let row = Row::new(i, p, ctx);
        for (&j, spring) in upper[..inside].iter().zip(xi.slots(first..first + inside)) {
            let j = j as usize;
            if let Some(po) =
                pair_forces((&row, j), p, (ctx, near), spring, pending, lubricated.list)
            {
                f[k] += po.force;
                t[k] += po.torque_first;
                f[j - lo] -= po.force;
                t[j - lo] += po.torque_second;
                tally[k].record(po.overlap);
                tally[j - lo].record(po.overlap);
            }
        }
        if let Some((c, _)) = later {
            let later_slots = half[i] as usize + inside..half[i + 1] as usize;
            for (po, _) in c.slots[later_slots.clone()]
                .iter()
                .zip(&c.active[later_slots])
                .filter(|(_, a)| **a)
            {
                f[k] += po.force;
                t[k] += po.torque_first;
                tally[k].record(po.overlap);
            }
            // ascending partner index: the later blocks' partners after the block's own
            lubricated.list.extend_from_slice(&outputs[k].later);
        }
        lubricated.end_pairs((k, i), start);
        let out = &mut outputs[k];
        out.tally = tally[k];
        let (mut force, mut torque) = (f[k], t[k]);
        wall_and_body_forces(
            i,
            p,
            (ctx, &near.step),
            (&mut *out, &mut *lubricated.list),
            &mut walls[k],
            (&mut force, &mut torque),
            clearance,
        );
        lubricated.close(k, p.mass[i]);
        f[k] = force;
        t[k] = torque;
        // particle i has all its contributions now
        worst = worst.max(out.finish(p.radius[i]));
    }
    worst
}
