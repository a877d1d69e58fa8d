//! The microscopic event log (SPEC §8 "events"; issue 5 item 5).
//!
//! An [`EventDetector`] observes the state every `every` steps (the first observation,
//! after the first step it sees, is the baseline and emits nothing), builds the contact
//! graph and clusters ([`super::contacts`], [`super::clusters`]) and compares them with the
//! previous observation, particle by particle through their stable ids:
//!
//! | kind | when | `particle` | `other` | `gap` |
//! |---|---|---|---|---|
//! | `attach_primary`, `attach_secondary` | a particle enters the attached set | its id | wall index, or −1 when it attached through a particle | its wall gap, or its smallest gap to an attached partner |
//! | `detach` | an attached particle leaves the attached set | its id | −1 | none |
//! | `reentrain` | a detached particle, not attached since, is one diameter (2a) or more from where it detached (minimum image) | its id | −1 | none |
//! | `cluster_break` | the members of a cluster of ≥ 2 (still present) now lie in ≥ 2 clusters; one event per split cluster | its old label | number of pieces | none |
//! | `cluster_attach` | an attached cluster of ≥ 2 none of whose members was attached, two of which were already in one cluster | its label | its size | none |
//! | `glide` | an attached particle touching a wall moves along it (velocity minus its wall-normal part) faster than `glide_speed`; once when it starts | its id | wall index | its wall gap |
//! | `secondary_to_primary` | an attached particle held in the secondary minimum now sits in the primary one (its gap fell below the barrier) | its id | wall index, or −1 through a particle | its gap |
//!
//! Attributed attachments (SPEC §9.1, "collisions push particles over the barrier"): an
//! `attach_primary`, `attach_secondary` or `secondary_to_primary` event carries in
//! `partner` the id of the particle whose contact with it began most recently, and in
//! `partner_time` the observation at which it began, when that contact began within the
//! last `cause_window` observations (this one included); otherwise `partner` is −1. A
//! contact is a pair of the contact graph (within its bond gap); it begins at the first
//! observation that sees the pair (pairs present at the baseline never begin). For an
//! attachment through a particle the attaching contact is itself the cause; for a wall
//! attachment or a crossing of the wall's barrier it is a collision.
//!
//! Primary or secondary: the gap is compared with the position of the energy barrier of
//! the particle–wall (or particle–particle) kind ([`super::contacts::KindRule::barrier`]):
//! below it the particle sits in the primary minimum, above it in the secondary one; a kind
//! without a barrier attaches in the primary minimum. Particles deleted between
//! observations leave no event. Events of one observation come in a fixed order (particle
//! events by ascending id, then re-entrainments, then cluster events by label), and only
//! ids enter the comparison, so the log is independent of storage order and thread count.
//! The detector's state ([`EventState`]) is part of the checkpoint: a restarted run emits
//! the same events as the uninterrupted one.

use serde::{Deserialize, Serialize};

use super::clusters::{Clusters, clusters};
use super::contacts::{BondRules, ContactGraph, State, contact_graph};
use crate::Vec3;
use crate::error::{Check, Error, Result};

/// Default glide threshold, m/s.
pub const DEFAULT_GLIDE_SPEED: f64 = 1e-4;
/// Default window of an attachment's cause, observations (this one and the previous).
pub const DEFAULT_CAUSE_WINDOW: u64 = 2;

/// Event detection settings (part of the simulation configuration).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EventSpec {
    /// Observe every this many steps (≥ 1).
    pub every: u64,
    /// Bond gap of particle pairs, m (None: from each pair kind's profile, see
    /// [`super::thresholds`]).
    #[serde(default)]
    pub bond_gap: Option<f64>,
    /// Attachment gap of particle–wall kinds, m (None: `bond_gap` if given, else from the
    /// profiles).
    #[serde(default)]
    pub wall_gap: Option<f64>,
    /// Tangential speed above which an attached particle glides, m/s.
    #[serde(default = "default_glide_speed")]
    pub glide_speed: f64,
    /// Observations back within which a contact that began is an attachment's cause (≥ 1;
    /// stored only when not the default, so that older configurations read the same).
    #[serde(
        default = "default_cause_window",
        skip_serializing_if = "is_default_cause_window"
    )]
    pub cause_window: u64,
}

fn default_glide_speed() -> f64 {
    DEFAULT_GLIDE_SPEED
}

fn default_cause_window() -> u64 {
    DEFAULT_CAUSE_WINDOW
}

fn is_default_cause_window(w: &u64) -> bool {
    *w == DEFAULT_CAUSE_WINDOW
}

fn no_partner() -> i64 {
    -1
}

impl EventSpec {
    /// Checks the ranges: every ≥ 1, gaps ≥ 0 m, glide_speed > 0 m/s.
    pub fn validated(self) -> Result<Self> {
        if self.every == 0 {
            return Err(Error::OutOfRange {
                parameter: "events.every".into(),
                unit: "steps",
                value: 0.0,
                valid: ">= 1 steps".into(),
            });
        }
        if let Some(g) = self.bond_gap {
            Check::new("events.bond_gap", "m", g).non_negative()?;
        }
        if let Some(g) = self.wall_gap {
            Check::new("events.wall_gap", "m", g).non_negative()?;
        }
        Check::new("events.glide_speed", "m/s", self.glide_speed).positive()?;
        if self.cause_window == 0 {
            return Err(Error::OutOfRange {
                parameter: "events.cause_window".into(),
                unit: "observations",
                value: 0.0,
                valid: ">= 1 observations".into(),
            });
        }
        Ok(self)
    }
}

/// What happened.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// Attached in the primary minimum.
    AttachPrimary,
    /// Attached in the secondary minimum.
    AttachSecondary,
    /// Left the attached set.
    Detach,
    /// Carried away (one diameter) after detaching.
    Reentrain,
    /// A cluster split.
    ClusterBreak,
    /// A cluster attached as a whole.
    ClusterAttach,
    /// Started gliding along a wall.
    Glide,
    /// Moved from the secondary into the primary minimum while attached.
    SecondaryToPrimary,
}

impl EventKind {
    /// Every kind, in code order (the HDF5 `kind` code is the index).
    pub const ALL: [EventKind; 8] = [
        Self::AttachPrimary,
        Self::AttachSecondary,
        Self::Detach,
        Self::Reentrain,
        Self::ClusterBreak,
        Self::ClusterAttach,
        Self::Glide,
        Self::SecondaryToPrimary,
    ];

    /// The name used in files and in Python.
    pub fn name(self) -> &'static str {
        match self {
            Self::AttachPrimary => "attach_primary",
            Self::AttachSecondary => "attach_secondary",
            Self::Detach => "detach",
            Self::Reentrain => "reentrain",
            Self::ClusterBreak => "cluster_break",
            Self::ClusterAttach => "cluster_attach",
            Self::Glide => "glide",
            Self::SecondaryToPrimary => "secondary_to_primary",
        }
    }

    /// The code stored in files (index in [`EventKind::ALL`]).
    pub fn code(self) -> u8 {
        Self::ALL.iter().position(|&k| k == self).unwrap_or(0) as u8
    }
}

/// One event.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Time of the observation, s.
    pub time: f64,
    /// Step of the observation.
    pub step: u64,
    /// What happened.
    pub kind: EventKind,
    /// Particle id (for cluster events, the cluster label).
    pub particle: u64,
    /// Wall index, cluster size or piece count, or −1 (table in the module documentation).
    pub other: i64,
    /// Surface gap, m, where it has one.
    pub gap: Option<f64>,
    /// An attachment's cause: the particle whose contact began within the cause window,
    /// or −1 (module documentation).
    #[serde(default = "no_partner")]
    pub partner: i64,
    /// Time at which the cause's contact began, s.
    #[serde(default)]
    pub partner_time: Option<f64>,
}

/// What the detector remembers of a particle from the previous observation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Observed {
    /// Particle id.
    pub id: u64,
    /// Attached.
    pub attached: bool,
    /// Gliding.
    pub gliding: bool,
    /// Cluster label.
    pub cluster: u64,
    /// Attached in the primary minimum (false when detached or in the secondary one).
    #[serde(default)]
    pub primary: bool,
}

/// The most recent contact of a particle that began: with whom, at which observation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Touch {
    /// Particle id.
    pub id: u64,
    /// The partner's id.
    pub partner: u64,
    /// Observation number at which the contact began.
    pub observation: u64,
    /// Its time, s.
    pub time: f64,
}

/// A detached particle waiting to be re-entrained.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Detached {
    /// Particle id.
    pub id: u64,
    /// Centre when it detached, m.
    pub position: Vec3,
    /// Radius, m.
    pub radius: f64,
}

/// The detector's restartable state.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EventState {
    /// Whether the baseline observation has been made.
    pub observed: bool,
    /// The previous observation, by ascending id.
    pub particles: Vec<Observed>,
    /// Detached particles not yet re-entrained or re-attached, by ascending id.
    pub detached: Vec<Detached>,
    /// Every event so far.
    pub events: Vec<Event>,
    /// Observations made so far (the baseline is number 0).
    #[serde(default)]
    pub observations: u64,
    /// The previous observation's contact pairs, as (smaller id, larger id), sorted.
    #[serde(default)]
    pub contacts: Vec<[u64; 2]>,
    /// Each present particle's most recent contact that began, by ascending id.
    #[serde(default)]
    pub touched: Vec<Touch>,
}

/// The event detector of a simulation.
#[derive(Clone, Debug, PartialEq)]
pub struct EventDetector {
    spec: EventSpec,
    rules: BondRules,
    state: EventState,
}

/// Where an attached particle is held.
#[derive(Clone, Copy, Debug)]
struct Minimum {
    /// Wall index, or −1 through a particle.
    other: i64,
    /// Its gap, m (NaN when attached without a direct contact).
    gap: f64,
    /// In the primary minimum.
    primary: bool,
}

/// The particle's direct wall contact with the smallest gap: (wall, gap, normal).
fn closest_walls(graph: &ContactGraph) -> Vec<Option<(u32, f64, Vec3)>> {
    let mut best: Vec<Option<(u32, f64, Vec3)>> = vec![None; graph.n];
    for b in &graph.walls {
        let slot = &mut best[b.particle as usize];
        if slot.is_none_or(|(_, g, _)| b.gap < g) {
            *slot = Some((b.wall, b.gap, b.normal));
        }
    }
    best
}

impl EventDetector {
    /// A detector with `spec` (validated) and the contact `rules` of the simulation.
    pub fn new(spec: EventSpec, rules: BondRules) -> Result<Self> {
        Ok(Self {
            spec: spec.validated()?,
            rules,
            state: EventState::default(),
        })
    }

    /// The settings.
    pub fn spec(&self) -> &EventSpec {
        &self.spec
    }

    /// The contact rules in use.
    pub fn rules(&self) -> &BondRules {
        &self.rules
    }

    /// Every event so far.
    pub fn events(&self) -> &[Event] {
        &self.state.events
    }

    /// The restartable state.
    pub fn state(&self) -> &EventState {
        &self.state
    }

    /// Restores a state saved by [`EventDetector::state`].
    pub fn restore(&mut self, state: EventState) {
        self.state = state;
    }

    /// Observes when `step` is a multiple of `every` (or for the baseline); call after
    /// every step.
    pub fn after_step(
        &mut self,
        step: u64,
        time: f64,
        state: &State<'_>,
        velocities: &[Vec3],
    ) -> Result<()> {
        if self.state.observed && step % self.spec.every != 0 {
            return Ok(());
        }
        self.observe(step, time, state, velocities)
    }

    /// Observes `state` now and appends the events since the previous observation.
    pub fn observe(
        &mut self,
        step: u64,
        time: f64,
        state: &State<'_>,
        velocities: &[Vec3],
    ) -> Result<()> {
        if velocities.len() != state.len() {
            return Err(Error::Invalid {
                parameter: "velocities".into(),
                reason: format!("{} for {} particles", velocities.len(), state.len()),
            });
        }
        let graph = contact_graph(state, &self.rules)?;
        let cl = clusters(state.ids, &graph)?;
        let wall = closest_walls(&graph);
        let n = state.len();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_unstable_by_key(|&i| state.ids[i]);
        let gliding: Vec<bool> = (0..n)
            .map(|i| {
                cl.attached[i]
                    && wall[i].is_some_and(|(_, _, normal)| {
                        let v = velocities[i];
                        (v - v.dot(&normal) * normal).norm() > self.spec.glide_speed
                    })
            })
            .collect();
        let minimum = self.minima(state, &graph, &cl, &wall);
        let current: Vec<Observed> = order
            .iter()
            .map(|&i| Observed {
                id: state.ids[i],
                attached: cl.attached[i],
                gliding: gliding[i],
                cluster: cl.label[i],
                primary: minimum[i].is_some_and(|m| m.primary),
            })
            .collect();
        let mut contacts: Vec<[u64; 2]> = graph
            .pairs
            .iter()
            .map(|&[i, j]| {
                let (a, b) = (state.ids[i as usize], state.ids[j as usize]);
                [a.min(b), a.max(b)]
            })
            .collect();
        contacts.sort_unstable();
        contacts.dedup();
        if self.state.observed {
            self.state.observations += 1;
            self.touch(time, &contacts, &current);
            let new = self.compare(step, time, state, &cl, &minimum, &wall, &order, &current);
            self.state.events.extend(new);
        }
        self.state.contacts = contacts;
        self.state.particles = current;
        self.state.observed = true;
        Ok(())
    }

    /// Where each attached particle is held: through its closest wall contact, else
    /// through its closest attached partner, and whether in the primary minimum (its gap
    /// below the kind's barrier, or a kind without one).
    fn minima(
        &self,
        state: &State<'_>,
        graph: &ContactGraph,
        cl: &Clusters,
        wall: &[Option<(u32, f64, Vec3)>],
    ) -> Vec<Option<Minimum>> {
        // smallest gap to a partner in the attached set: (gap, partner species)
        let mut partner: Vec<Option<(f64, u16)>> = vec![None; graph.n];
        for (&[i, j], &gap) in graph.pairs.iter().zip(&graph.gaps) {
            for (a, b) in [(i as usize, j as usize), (j as usize, i as usize)] {
                if cl.attached[b] && partner[a].is_none_or(|(g, _)| gap < g) {
                    partner[a] = Some((gap, state.species[b]));
                }
            }
        }
        (0..graph.n)
            .map(|i| {
                if !cl.attached[i] {
                    return None;
                }
                let si = state.species[i] as usize;
                let (other, gap, barrier) = match (wall[i], partner[i]) {
                    (Some((w, gap, _)), _) => {
                        (w as i64, gap, self.rules.wall(si, w as usize).barrier)
                    }
                    (None, Some((gap, sj))) => (-1, gap, self.rules.pair(si, sj as usize).barrier),
                    (None, None) => (-1, f64::NAN, None),
                };
                let primary = !matches!(barrier, Some(b) if gap >= b);
                Some(Minimum {
                    other,
                    gap,
                    primary,
                })
            })
            .collect()
    }

    /// Records the contacts that began since the previous observation (pairs of
    /// `contacts` it did not have) as each member's most recent one, and forgets the
    /// particles no longer present.
    fn touch(&mut self, time: f64, contacts: &[[u64; 2]], current: &[Observed]) {
        let obs = self.state.observations;
        let mut touched: std::collections::BTreeMap<u64, Touch> =
            self.state.touched.iter().map(|t| (t.id, *t)).collect();
        for &[a, b] in contacts {
            if self.state.contacts.binary_search(&[a, b]).is_ok() {
                continue;
            }
            for (id, partner) in [(a, b), (b, a)] {
                touched.insert(
                    id,
                    Touch {
                        id,
                        partner,
                        observation: obs,
                        time,
                    },
                );
            }
        }
        self.state.touched = touched
            .into_values()
            .filter(|t| current.binary_search_by_key(&t.id, |o| o.id).is_ok())
            .collect();
    }

    #[allow(clippy::too_many_arguments)]
    fn compare(
        &mut self,
        step: u64,
        time: f64,
        state: &State<'_>,
        cl: &Clusters,
        minimum: &[Option<Minimum>],
        wall: &[Option<(u32, f64, Vec3)>],
        order: &[usize],
        current: &[Observed],
    ) -> Vec<Event> {
        let event = |kind, particle, other, gap| Event {
            time,
            step,
            kind,
            particle,
            other,
            gap,
            partner: -1,
            partner_time: None,
        };
        // the cause of an attachment of `particle` now: (partner, time its contact began)
        let (touched, obs, window) = (
            self.state.touched.clone(),
            self.state.observations,
            self.spec.cause_window,
        );
        let cause_of = |id: u64| {
            let t = touched[touched.binary_search_by_key(&id, |t| t.id).ok()?];
            (obs - t.observation < window).then_some((t.partner, t.time))
        };
        let attributed = |kind, particle, other, gap: f64| {
            let cause = cause_of(particle);
            Event {
                partner: cause.map_or(-1, |(p, _)| p as i64),
                partner_time: cause.map(|(_, t)| t),
                ..event(kind, particle, other, gap.is_finite().then_some(gap))
            }
        };
        let previous = std::mem::take(&mut self.state.particles);
        let prev = |id: u64| {
            previous
                .binary_search_by_key(&id, |o| o.id)
                .ok()
                .map(|k| previous[k])
        };
        let mut out = Vec::new();
        let mut detached = std::mem::take(&mut self.state.detached);
        for (&i, now) in order.iter().zip(current) {
            let before = prev(now.id);
            let was_attached = before.is_some_and(|o| o.attached);
            if let Some(m) = minimum[i] {
                if !was_attached {
                    let kind = if m.primary {
                        EventKind::AttachPrimary
                    } else {
                        EventKind::AttachSecondary
                    };
                    out.push(attributed(kind, now.id, m.other, m.gap));
                    detached.retain(|d| d.id != now.id);
                } else if m.primary && !before.is_some_and(|o| o.primary) {
                    out.push(attributed(
                        EventKind::SecondaryToPrimary,
                        now.id,
                        m.other,
                        m.gap,
                    ));
                }
            }
            if was_attached && !now.attached {
                out.push(event(EventKind::Detach, now.id, -1, None));
                detached.push(Detached {
                    id: now.id,
                    position: state.positions[i],
                    radius: state.radii[i],
                });
            }
            if now.gliding && !before.is_some_and(|o| o.gliding) {
                let (w, gap, _) = wall[i].unwrap_or((0, f64::NAN, Vec3::zeros()));
                out.push(event(
                    EventKind::Glide,
                    now.id,
                    w as i64,
                    gap.is_finite().then_some(gap),
                ));
            }
        }
        // re-entrainment of the detached particles still present
        let index = |id: u64| {
            current
                .binary_search_by_key(&id, |o| o.id)
                .ok()
                .map(|k| order[k])
        };
        detached.sort_unstable_by_key(|d| d.id);
        detached.retain(|d| {
            let Some(i) = index(d.id) else {
                return false; // deleted
            };
            let moved = state
                .domain
                .minimum_image(state.positions[i] - d.position)
                .norm();
            if moved >= 2.0 * d.radius {
                out.push(event(EventKind::Reentrain, d.id, -1, None));
                false
            } else {
                true
            }
        });
        self.state.detached = detached;
        // cluster breakage: previous clusters of ≥ 2 whose present members are now in ≥ 2
        let mut groups: Vec<(u64, u64)> = previous.iter().map(|o| (o.cluster, o.id)).collect();
        groups.sort_unstable();
        for chunk in groups.chunk_by(|a, b| a.0 == b.0) {
            if chunk.len() < 2 {
                continue;
            }
            let mut labels: Vec<u64> = chunk
                .iter()
                .filter_map(|&(_, id)| index(id).map(|i| cl.label[i]))
                .collect();
            labels.sort_unstable();
            labels.dedup();
            if labels.len() >= 2 {
                out.push(event(
                    EventKind::ClusterBreak,
                    chunk[0].0,
                    labels.len() as i64,
                    None,
                ));
            }
        }
        // re-attachment of clusters
        let mut now_groups: Vec<(u64, u64)> = current.iter().map(|o| (o.cluster, o.id)).collect();
        now_groups.sort_unstable();
        for chunk in now_groups.chunk_by(|a, b| a.0 == b.0) {
            let members: Vec<Option<Observed>> = chunk.iter().map(|&(_, id)| prev(id)).collect();
            let attached_now = index(chunk[0].1).is_some_and(|i| cl.attached[i]);
            if chunk.len() < 2 || !attached_now || members.iter().flatten().any(|o| o.attached) {
                continue;
            }
            let mut old: Vec<u64> = members.iter().flatten().map(|o| o.cluster).collect();
            old.sort_unstable();
            let together = old.windows(2).any(|w| w[0] == w[1]);
            if together {
                out.push(event(
                    EventKind::ClusterAttach,
                    chunk[0].0,
                    chunk.len() as i64,
                    None,
                ));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests;
