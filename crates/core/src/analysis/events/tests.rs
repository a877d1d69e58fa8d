//! Tests of the event detector on unit spheres over a floor: cluster breaks, collisions
//! and crossings, primary and secondary attachment, glides, detachment and
//! re-entrainment, cluster reattachment, and its state through JSON and a restore.

use super::*;
use crate::analysis::contacts::KindRule;
use crate::domain::Domain;
use crate::walls::{Wall, WallShape};

/// Unit spheres over a floor at z = 0: pairs bond when touching, walls attach up to a
/// gap of 0.5 with a barrier at 0.2.
struct Bench {
    domain: Domain,
    walls: Vec<Wall>,
    detector: EventDetector,
    step: u64,
}

impl Bench {
    fn new() -> Self {
        let walls = vec![
            Wall::new(
                "floor",
                WallShape::Plane {
                    point: Vec3::zeros(),
                    normal: Vec3::z(),
                },
            )
            .unwrap(),
        ];
        let rules = BondRules::new(
            1,
            1,
            vec![KindRule {
                gap: 0.0,
                barrier: None,
            }],
            vec![KindRule {
                gap: 0.5,
                barrier: Some(0.2),
            }],
        )
        .unwrap();
        let spec = EventSpec {
            every: 1,
            bond_gap: None,
            wall_gap: None,
            glide_speed: 1e-4,
            cause_window: DEFAULT_CAUSE_WINDOW,
        };
        Self {
            domain: Domain::new(Vec3::repeat(-50.0), Vec3::repeat(50.0), [false; 3]).unwrap(),
            walls,
            detector: EventDetector::new(spec, rules).unwrap(),
            step: 0,
        }
    }

    /// Observes particles `ids` at `x` with velocities `v`; returns the new events.
    fn observe(&mut self, ids: &[u64], x: &[Vec3], v: &[Vec3]) -> Vec<Event> {
        let before = self.detector.events().len();
        let radii = vec![1.0; x.len()];
        let species = vec![0; x.len()];
        let state = State {
            domain: &self.domain,
            ids,
            species: &species,
            positions: x,
            radii: &radii,
            walls: &self.walls,
        };
        self.step += 1;
        self.detector
            .after_step(self.step, self.step as f64 * 1e-3, &state, v)
            .unwrap();
        self.detector.events()[before..].to_vec()
    }
}

fn at(x: f64, y: f64, z: f64) -> Vec3 {
    Vec3::new(x, y, z)
}

fn kinds(e: &[Event]) -> Vec<EventKind> {
    e.iter().map(|e| e.kind).collect()
}

/// A chain of four touching spheres away from the wall; half of it is moved away:
/// exactly one cluster_break, labelled by the chain's smallest id, with 2 pieces. The
/// same in any storage order.
#[test]
fn split_cluster_gives_one_break_event() {
    for reverse in [false, true] {
        let mut b = Bench::new();
        let mut ids = vec![4u64, 5, 6, 7];
        let mut x = vec![
            at(0.0, 0.0, 10.0),
            at(2.0, 0.0, 10.0),
            at(4.0, 0.0, 10.0),
            at(6.0, 0.0, 10.0),
        ];
        if reverse {
            ids.reverse();
            x.reverse();
        }
        let v = vec![Vec3::zeros(); 4];
        assert!(
            b.observe(&ids, &x, &v).is_empty(),
            "the baseline emits nothing"
        );
        assert!(b.observe(&ids, &x, &v).is_empty());
        for k in 0..4 {
            if ids[k] >= 6 {
                x[k].x += 5.0;
            }
        }
        let e = b.observe(&ids, &x, &v);
        assert_eq!(kinds(&e), vec![EventKind::ClusterBreak]);
        assert_eq!((e[0].particle, e[0].other, e[0].gap), (4, 2, None));
        assert!(b.observe(&ids, &x, &v).is_empty(), "one event per split");
    }
}

/// SPEC §9.1's mechanism, attributed. Particle 1 rests in the wall's secondary minimum
/// (gap 0.35); particle 2 arrives and touches it; later particle 1 sits in the primary
/// minimum (gap 0.1): one `secondary_to_primary` event whose partner is 2, with the
/// time their contact began, when the crossing follows within the cause window (2
/// observations). Without the collision, or with the collision 2 observations before
/// the crossing, it has no cause. Checked to fail with the window test written `<=`
/// (the old collision is then blamed).
#[test]
fn a_crossing_after_a_collision_is_attributed_to_it() {
    let far = at(10.0, 0.0, 5.0);
    let touching = at(2.0, 0.0, 1.35);
    for (collide_at, cross_at, blamed) in [(2, 3, true), (2, 4, false), (99, 3, false)] {
        let mut b = Bench::new();
        let ids = [1, 2];
        let v = vec![Vec3::zeros(); 2];
        b.observe(&ids, &[at(0.0, 0.0, 5.0), far], &v);
        let e = b.observe(&ids, &[at(0.0, 0.0, 1.35), far], &v);
        assert_eq!(kinds(&e), vec![EventKind::AttachSecondary]);
        assert_eq!(e[0].partner, -1, "it arrived alone");
        let mut crossing = Vec::new();
        for obs in 2..=cross_at {
            let z = if obs == cross_at { 1.1 } else { 1.35 };
            let x2 = if obs == collide_at { touching } else { far };
            let e = b.observe(&ids, &[at(0.0, 0.0, z), x2], &v);
            // (the pair's cluster breaking is labelled 1 too)
            crossing.extend(
                e.into_iter()
                    .filter(|e| e.particle == 1 && e.kind != EventKind::ClusterBreak),
            );
        }
        assert_eq!(kinds(&crossing), vec![EventKind::SecondaryToPrimary]);
        let c = crossing[0];
        assert_eq!((c.other, c.gap.map(|g| (g * 1e6).round())), (0, Some(1e5)));
        if blamed {
            // observations are at step × 1 ms: the contact began at the third one
            assert_eq!((c.partner, c.partner_time), (2, Some(3e-3)));
        } else {
            assert_eq!((c.partner, c.partner_time), (-1, None));
        }
    }
}

/// Particles arriving at gaps on either side of the wall barrier (0.2): primary at 0.1,
/// secondary at 0.35; a third beyond the attachment gap (0.5) stays free.
#[test]
fn primary_and_secondary_attachment() {
    let mut b = Bench::new();
    let ids = [1, 2, 3];
    let v = vec![Vec3::zeros(); 3];
    b.observe(
        &ids,
        &[at(0.0, 0.0, 5.0), at(5.0, 0.0, 5.0), at(10.0, 0.0, 5.0)],
        &v,
    );
    let e = b.observe(
        &ids,
        &[at(0.0, 0.0, 1.1), at(5.0, 0.0, 1.35), at(10.0, 0.0, 1.6)],
        &v,
    );
    assert_eq!(
        kinds(&e),
        vec![EventKind::AttachPrimary, EventKind::AttachSecondary]
    );
    assert_eq!((e[0].particle, e[0].other), (1, 0));
    assert_eq!((e[1].particle, e[1].other), (2, 0));
    assert!((e[0].gap.unwrap() - 0.1).abs() < 1e-12 && (e[1].gap.unwrap() - 0.35).abs() < 1e-12);
}

/// A particle on the wall starts moving along it: one glide event however long it
/// keeps moving; moving along the normal is no glide; a new start is a new event.
#[test]
fn glide_is_reported_once_per_start() {
    let mut b = Bench::new();
    let ids = [9];
    let x = [at(0.0, 0.0, 1.1)];
    let rest = [Vec3::zeros()];
    let slide = [at(2e-4, 1e-4, 5e-3)];
    b.observe(&ids, &x, &rest);
    assert!(b.observe(&ids, &x, &[at(0.0, 0.0, 5e-3)]).is_empty());
    let e = b.observe(&ids, &x, &slide);
    assert_eq!(kinds(&e), vec![EventKind::Glide]);
    assert_eq!((e[0].particle, e[0].other), (9, 0));
    for _ in 0..3 {
        assert!(b.observe(&ids, &x, &slide).is_empty());
    }
    assert!(b.observe(&ids, &x, &rest).is_empty());
    assert_eq!(kinds(&b.observe(&ids, &x, &slide)), vec![EventKind::Glide]);
}

/// Detachment, then re-entrainment once the particle is one diameter (2) from where it
/// detached; a re-attachment cancels a pending re-entrainment.
#[test]
fn detach_then_reentrain() {
    let mut b = Bench::new();
    let ids = [3, 4];
    let v = vec![Vec3::zeros(); 2];
    b.observe(&ids, &[at(0.0, 0.0, 1.1), at(10.0, 0.0, 1.1)], &v);
    let e = b.observe(&ids, &[at(0.0, 0.0, 2.0), at(10.0, 0.0, 2.0)], &v);
    assert_eq!(kinds(&e), vec![EventKind::Detach, EventKind::Detach]);
    let e = b.observe(&ids, &[at(1.0, 0.0, 2.0), at(10.0, 0.0, 1.15)], &v);
    assert_eq!(kinds(&e), vec![EventKind::AttachPrimary]);
    let e = b.observe(&ids, &[at(2.0, 0.0, 2.5), at(10.0, 0.0, 1.15)], &v);
    assert_eq!(kinds(&e), vec![EventKind::Reentrain]);
    assert_eq!(e[0].particle, 3);
    // particle 4 re-attached: it is no longer waiting to be re-entrained
    assert!(b.detector.state().detached.is_empty());
    assert!(
        b.observe(&ids, &[at(9.0, 0.0, 9.0), at(30.0, 0.0, 1.15)], &v)
            .is_empty()
    );
}

/// A free pair lands on the wall as a whole: both members attach (one through the
/// wall, one through its partner) and one cluster_attach of size 2; two singles landing
/// side by side are no cluster attachment.
#[test]
fn cluster_reattachment() {
    let mut b = Bench::new();
    let ids = [20, 21, 30, 31];
    let v = vec![Vec3::zeros(); 4];
    b.observe(
        &ids,
        &[
            at(0.0, 0.0, 5.0),
            at(2.0, 0.0, 5.0),
            at(10.0, 0.0, 5.0),
            at(14.0, 0.0, 5.0),
        ],
        &v,
    );
    let e = b.observe(
        &ids,
        &[
            at(0.0, 0.0, 1.1),
            at(0.0, 0.0, 3.1),
            at(10.0, 0.0, 1.1),
            at(12.0, 0.0, 1.1),
        ],
        &v,
    );
    assert_eq!(
        kinds(&e),
        vec![
            EventKind::AttachPrimary,
            EventKind::AttachPrimary,
            EventKind::AttachPrimary,
            EventKind::AttachPrimary,
            EventKind::ClusterAttach
        ]
    );
    assert_eq!((e[1].particle, e[1].other), (21, -1));
    assert!(e[1].gap.unwrap().abs() < 1e-12);
    assert_eq!((e[4].particle, e[4].other), (20, 2));
}

#[test]
fn state_survives_json_and_restore() {
    let mut b = Bench::new();
    let ids = [1, 2];
    let v = vec![Vec3::zeros(); 2];
    b.observe(&ids, &[at(0.0, 0.0, 1.1), at(2.0, 0.0, 1.1)], &v);
    b.observe(&ids, &[at(0.0, 0.0, 3.0), at(2.0, 0.0, 1.1)], &v);
    let json = serde_json::to_string(b.detector.state()).unwrap();
    let back: EventState = serde_json::from_str(&json).unwrap();
    assert_eq!(&back, b.detector.state());
    assert_eq!(back.detached.len(), 1);
    let e = EventSpec {
        every: 0,
        bond_gap: None,
        wall_gap: None,
        glide_speed: 1e-4,
        cause_window: DEFAULT_CAUSE_WINDOW,
    }
    .validated()
    .unwrap_err();
    assert!(e.to_string().contains("events.every"));
}
