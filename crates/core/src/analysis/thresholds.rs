//! Default contact thresholds of a simulation's pair kinds, read off each kind's potential
//! profile ([`crate::profile`], computed from the closest approach to the kind's colloid
//! cut-off with the simulation's own materials, medium and interactions):
//!
//! - particle–particle: the primary-minimum range (SPEC §8), i.e. the position of the
//!   energy barrier; without a barrier, the closest approach D_min (the primary minimum
//!   itself, reached by any adhering pair).
//! - particle–wall: the attachment range includes the secondary minimum, so that a
//!   particle held there (the one that glides along walls, SPEC §9) counts as attached and
//!   its attachment can be reported as secondary: the position of the largest attractive
//!   force beyond the secondary minimum (a particle pulled farther leaves the well);
//!   without a secondary minimum, the barrier position, else D_min.
//! - no colloid forces: 0 (contact = overlap or touching).
//!
//! The barrier position of every kind is kept to tell primary from secondary attachments.

use super::contacts::{BondRules, KindRule};
use crate::error::Result;
use crate::profile::{Profile, ProfileRequest, profile};
use crate::simulation::Simulation;

/// Profile resolution (log-spaced separations from D_min to the cut-off).
pub const PROFILE_POINTS: usize = 4000;

fn kind_profile(
    sim: &Simulation,
    a: usize,
    other: Option<usize>,
    wall: Option<usize>,
    cutoff: f64,
) -> Result<Profile> {
    let cfg = sim.config();
    let species = &cfg.species[a];
    let (material, other_radius) = match (other, wall) {
        (Some(b), _) => (
            cfg.species[b].material.clone(),
            Some(cfg.species[b].radius()),
        ),
        (None, Some(w)) => (cfg.walls[w].material.clone(), None),
        (None, None) => unreachable!("a kind has a partner"),
    };
    let interactions = cfg.interactions.clone().unwrap_or_default();
    profile(&ProfileRequest {
        particle: species.material.clone(),
        radius: species.radius(),
        other: material,
        other_radius,
        medium: cfg.medium.clone(),
        d_max: cutoff.max(1.02 * interactions.closest_approach),
        interactions,
        points: PROFILE_POINTS,
    })
}

fn pair_rule(p: &Profile) -> KindRule {
    let barrier = p.barrier.map(|b| b.distance);
    KindRule {
        gap: barrier.unwrap_or(p.distance[0]),
        barrier,
    }
}

fn wall_rule(p: &Profile) -> KindRule {
    let barrier = p.barrier.map(|b| b.distance);
    let gap = match p.secondary_minimum {
        Some(s) => {
            let start = p.distance.partition_point(|&d| d <= s.distance);
            p.distance[start..]
                .iter()
                .zip(&p.force[start..])
                .min_by(|a, b| a.1.total_cmp(b.1))
                .map_or(s.distance, |(&d, _)| d)
        }
        None => barrier.unwrap_or(p.distance[0]),
    };
    KindRule { gap, barrier }
}

/// The default rules of `sim` (module documentation).
pub fn default_rules(sim: &Simulation) -> Result<BondRules> {
    let cfg = sim.config();
    let (ns, nw) = (cfg.species.len(), cfg.walls.len());
    let none = KindRule {
        gap: 0.0,
        barrier: None,
    };
    let mut pair = vec![none; ns * ns];
    for a in 0..ns {
        for b in a..ns {
            if let Some(t) = &sim.pair_model(a, b).colloid {
                let rule = pair_rule(&kind_profile(sim, a, Some(b), None, t.cutoff())?);
                pair[a * ns + b] = rule;
                pair[b * ns + a] = rule;
            }
        }
    }
    let mut wall = vec![none; ns * nw];
    for s in 0..ns {
        for w in 0..nw {
            if let Some(t) = &sim.wall_model(s, w).colloid {
                wall[s * nw + w] = wall_rule(&kind_profile(sim, s, None, Some(w), t.cutoff())?);
            }
        }
    }
    BondRules::new(ns, nw, pair, wall)
}

/// The rules of `sim` for an event spec or a user request: the defaults with the pair gaps
/// replaced by `bond_gap` and the wall gaps by `wall_gap` (or by `bond_gap` when only
/// that is given), m.
pub fn rules_with(
    sim: &Simulation,
    bond_gap: Option<f64>,
    wall_gap: Option<f64>,
) -> Result<BondRules> {
    default_rules(sim)?.with_gaps(bond_gap, wall_gap.or(bond_gap))
}
