//! The tangential-spring store (SPEC §1.2 history): the pair springs ξ of the force loop,
//! one per slot of the neighbour lists' half list ([`PairSprings`]), carried across list
//! rebuilds as a list keyed by (lower id, higher id), and the per-particle wall springs
//! ([`History`], keyed by [`wall_key`]).
//!
//! Invariants: a slot's ξ is in the canonical frame of the pair's lower id (so that it does
//! not depend on which particle owns the slot); a slot not `engaged` holds ξ = 0; the keyed
//! list (`pending`) and every wall list are sorted by key (binary-searched by
//! [`find_keyed`], [`find`]); the slots follow one generation of the lists (`layout`), and
//! [`PairSprings::stash`] moves them to the keyed list before any change of the lists or
//! of the particle order.

use super::PairOutput;
use super::Tally;
use super::wall_cache::WallClearance;
use crate::Vec3;
use crate::neighbor::NeighborList;

/// One stored tangential spring.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct History {
    /// Partner key: the other particle's id, or [`wall_key`] for a wall contact.
    pub key: u64,
    /// Spring ξ in the canonical frame, m.
    pub xi: Vec3,
}

/// Key of the k-th contact of wall `wall` in a history list.
pub fn wall_key(wall: usize, k: usize) -> u64 {
    (1 << 63) | ((wall as u64) << 8) | k as u64
}

/// An id-keyed spring: (lower id, higher id, ξ in the frame of the lower id).
pub type KeyedSpring = (u64, u64, Vec3);

/// The tangential springs ξ of the particle pairs (SPEC §1.2 history), one per slot of the
/// neighbour lists' half list ([`NeighborList::half_offsets`]), updated in place by the
/// pair that owns the slot; zero while a pair is not in contact. When the lists are
/// rebuilt or the particles reordered, inserted or deleted, [`Self::stash`] first moves
/// the non-zero springs to a list keyed by the ids of the two particles; the next force
/// evaluation, on the new lists, picks each contact's spring from it (a merge by
/// (id, id) across rebuilds). Also holds the other state that follows the lists: the
/// buffers of the parallel pass and which particles are clear of every wall.
#[derive(Clone, Debug, Default)]
pub struct PairSprings {
    /// ξ per pair slot (frame of the lower id), m.
    pub(super) xi: Vec<Vec3>,
    /// Per pair slot: whether ξ may be non-zero (false: it is zero), see [`Spring`].
    pub(super) engaged: Vec<bool>,
    /// Generation of the neighbour lists whose slots `xi` follows (None: see `pending`).
    pub(super) layout: Option<u64>,
    /// Springs waiting for the next lists, sorted by (lower id, higher id).
    pub(super) pending: Vec<KeyedSpring>,
    /// Per-pair results of the parallel loop's pairs across blocks ([`super::force_block`]),
    /// slot-aligned with the half list (valid for those pairs, where `active`).
    pub(super) buffer: Vec<PairOutput>,
    /// Whether the pair of a slot across blocks is in range (a compact array, so that the
    /// many skin entries cost one byte each instead of a zero `PairOutput`).
    pub(super) active: Vec<bool>,
    /// Per-particle contact counts of the loop (compact: scattered to both partners).
    pub(super) tally: Vec<Tally>,
    /// Which particles are out of reach of every wall, refreshed with the lists.
    pub(super) clearance: WallClearance,
}

pub(super) fn pair_key(a: u64, b: u64) -> (u64, u64) {
    if a < b { (a, b) } else { (b, a) }
}

impl PairSprings {
    /// Moves the springs from the slots of `neighbors` (indices as in `ids`, the particle
    /// ids of that build) to the id-keyed list. Call it before the lists are rebuilt or
    /// invalidated and before particles are reordered, inserted or deleted; a second call
    /// before the next force evaluation does nothing.
    pub fn stash(&mut self, neighbors: &NeighborList, ids: &[u64]) {
        if self.layout != Some(neighbors.generation()) {
            return;
        }
        let half = neighbors.half_offsets();
        for i in 0..neighbors.len() {
            let first = half[i] as usize;
            for (k, &j) in neighbors.upper_neighbors(i).iter().enumerate() {
                let xi = self.xi[first + k];
                if xi != Vec3::zeros() {
                    let (a, b) = pair_key(ids[i], ids[j as usize]);
                    self.pending.push((a, b, xi));
                }
            }
        }
        self.pending.sort_unstable_by_key(|&(a, b, _)| (a, b));
        self.layout = None;
    }

    /// Replaces every spring by `springs` (any order; a pair listed twice must carry the
    /// same spring): e.g. from a checkpoint.
    pub fn set(&mut self, mut springs: Vec<KeyedSpring>) {
        springs.sort_unstable_by_key(|&(a, b, _)| (a, b));
        springs.dedup_by_key(|&mut (a, b, _)| (a, b));
        self.pending = springs;
        self.layout = None;
        self.xi.clear();
        self.engaged.clear();
    }

    /// The non-zero springs as (lower id, higher id, ξ), for particles with ids `ids`
    /// (indices as in the last build of `neighbors`).
    pub fn springs(&self, neighbors: &NeighborList, ids: &[u64]) -> Vec<KeyedSpring> {
        if self.layout != Some(neighbors.generation()) {
            return self.pending.clone();
        }
        let half = neighbors.half_offsets();
        let mut out = Vec::new();
        for i in 0..neighbors.len() {
            let first = half[i] as usize;
            for (k, &j) in neighbors.upper_neighbors(i).iter().enumerate() {
                let xi = self.xi[first + k];
                if xi != Vec3::zeros() {
                    let (a, b) = pair_key(ids[i], ids[j as usize]);
                    out.push((a, b, xi));
                }
            }
        }
        out
    }
}

pub(super) fn find(history: &[History], key: u64) -> Vec3 {
    match history.binary_search_by_key(&key, |h| h.key) {
        Ok(k) => history[k].xi,
        Err(_) => Vec3::zeros(),
    }
}

pub(super) fn find_keyed(springs: &[KeyedSpring], key: (u64, u64)) -> Vec3 {
    match springs.binary_search_by_key(&key, |&(a, b, _)| (a, b)) {
        Ok(k) => springs[k].2,
        Err(_) => Vec3::zeros(),
    }
}

/// A pair slot's spring ξ and whether it may be non-zero (false: ξ = 0). Most slots are
/// skin entries or pairs apart, whose springs are zero: releasing them reads a byte
/// instead of ξ's 24 (the load the pair loop waited on most), and writes nothing (not
/// dirtying their cache lines saves the memory traffic of writing them back).
pub(super) struct Spring<'a> {
    xi: &'a mut Vec3,
    engaged: &'a mut bool,
}

impl Spring<'_> {
    /// ξ (m).
    #[inline(always)]
    pub(super) fn get(&self) -> Vec3 {
        if *self.engaged {
            *self.xi
        } else {
            Vec3::zeros()
        }
    }

    /// Sets ξ (m) of a pair in contact.
    #[inline(always)]
    pub(super) fn set(&mut self, xi: Vec3) {
        *self.xi = xi;
        *self.engaged = true;
    }

    /// Zeroes the spring of a pair out of contact.
    #[inline(always)]
    pub(super) fn release(&mut self) {
        if *self.engaged {
            *self.xi = Vec3::zeros();
            *self.engaged = false;
        }
    }
}

/// The springs of a range of pair slots.
pub(super) struct SpringSlots<'a> {
    pub(super) xi: &'a mut [Vec3],
    pub(super) engaged: &'a mut [bool],
}

impl<'a> SpringSlots<'a> {
    pub(super) fn split_at(self, slots: usize) -> (Self, Self) {
        let (xi, xi_rest) = self.xi.split_at_mut(slots);
        let (engaged, engaged_rest) = self.engaged.split_at_mut(slots);
        (
            Self { xi, engaged },
            Self {
                xi: xi_rest,
                engaged: engaged_rest,
            },
        )
    }

    /// The spring of slot `s`.
    #[inline(always)]
    pub(super) fn slot(&mut self, s: usize) -> Spring<'_> {
        Spring {
            xi: &mut self.xi[s],
            engaged: &mut self.engaged[s],
        }
    }

    /// The springs of the slots `range`, in order.
    #[inline(always)]
    pub(super) fn slots(
        &mut self,
        range: std::ops::Range<usize>,
    ) -> impl Iterator<Item = Spring<'_>> {
        let (xi, engaged) = (&mut self.xi[range.clone()], &mut self.engaged[range]);
        xi.iter_mut()
            .zip(engaged)
            .map(|(xi, engaged)| Spring { xi, engaged })
    }
}
