//! The contact graph of a state (SPEC §8): particle pairs in contact and particle–wall
//! contacts.
//!
//! # Rule
//! A pair of particles i, j (radii aᵢ, aⱼ, centre distance r by the minimum image) is in
//! contact when its surface gap D = r − aᵢ − aⱼ satisfies
//!
//! D ≤ D_bond + ε (aᵢ + aⱼ),
//!
//! with D_bond the bond gap of the pair's kind ([`BondRules`]) and ε = [`TOUCH_TOLERANCE`]
//! a rounding guard, so that spheres built exactly touching (D = 0 up to the last bit)
//! count as in contact with D_bond = 0. An overlap (D < 0) is always a contact. A particle
//! and a wall are in contact with the same rule on the wall's gap D = distance − a
//! (ε a as the guard), taking the closest of the wall's contact points (a mesh may report
//! several). Walls are not imaged across periodic faces (as in the force loop).
//!
//! # Cost
//! Candidate pairs come from the engine's cell grid ([`NeighborList`], built with the
//! largest bond gap as its range), so the graph costs one neighbour build plus one wall
//! query per particle and wall; the result is independent of the thread count.

use serde::{Deserialize, Serialize};

use crate::Vec3;
use crate::domain::Domain;
use crate::error::{Check, Error, Result};
use crate::neighbor::NeighborList;
use crate::particles::ParticleSet;
use crate::walls::{Wall, WallContact};

/// Relative rounding guard ε of the contact rule (fraction of the sum of radii).
pub const TOUCH_TOLERANCE: f64 = 1e-9;

/// The contact rule of one pair kind (species–species or species–wall).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct KindRule {
    /// Bond gap D_bond, m (≥ 0): gaps up to it count as contacts.
    pub gap: f64,
    /// Position of the kind's energy barrier, m, when its profile has one: an attachment
    /// at a gap below it is in the primary minimum, above it in the secondary one.
    pub barrier: Option<f64>,
}

/// Contact rules of every pair kind of a simulation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BondRules {
    n_species: usize,
    n_walls: usize,
    /// Species × species (symmetric), row major.
    pair: Vec<KindRule>,
    /// Species × wall, row major.
    wall: Vec<KindRule>,
}

impl BondRules {
    /// Rules from per-kind lists: `pair` has `n_species²` entries (symmetric), `wall`
    /// has `n_species · n_walls`. Gaps must be finite and ≥ 0 m.
    pub fn new(
        n_species: usize,
        n_walls: usize,
        pair: Vec<KindRule>,
        wall: Vec<KindRule>,
    ) -> Result<Self> {
        if n_species == 0
            || pair.len() != n_species * n_species
            || wall.len() != n_species * n_walls
        {
            return Err(Error::Invalid {
                parameter: "bond rules".into(),
                reason: format!(
                    "{} pair and {} wall rules for {n_species} species and {n_walls} walls",
                    pair.len(),
                    wall.len()
                ),
            });
        }
        for r in pair.iter() {
            Check::new("bond_gap", "m", r.gap).non_negative()?;
        }
        for r in wall.iter() {
            Check::new("wall_gap", "m", r.gap).non_negative()?;
        }
        Ok(Self {
            n_species,
            n_walls,
            pair,
            wall,
        })
    }

    /// One species, `n_walls` walls, the same bond gap for pairs and walls (m), no barrier.
    pub fn uniform(n_walls: usize, bond_gap: f64, wall_gap: f64) -> Result<Self> {
        let rule = |gap| KindRule { gap, barrier: None };
        Self::new(
            1,
            n_walls,
            vec![rule(bond_gap)],
            vec![rule(wall_gap); n_walls],
        )
    }

    /// Number of species.
    pub fn n_species(&self) -> usize {
        self.n_species
    }

    /// Number of walls.
    pub fn n_walls(&self) -> usize {
        self.n_walls
    }

    /// Rule between species `a` and `b`.
    pub fn pair(&self, a: usize, b: usize) -> KindRule {
        self.pair[a * self.n_species + b]
    }

    /// Rule between species `s` and wall `w`.
    pub fn wall(&self, s: usize, w: usize) -> KindRule {
        self.wall[s * self.n_walls + w]
    }

    /// The same rules with every pair gap set to `bond_gap` and every wall gap to
    /// `wall_gap` where given (m); barriers are kept.
    pub fn with_gaps(&self, bond_gap: Option<f64>, wall_gap: Option<f64>) -> Result<Self> {
        let mut out = self.clone();
        if let Some(g) = bond_gap {
            let g = Check::new("bond_gap", "m", g).non_negative()?;
            out.pair.iter_mut().for_each(|r| r.gap = g);
        }
        if let Some(g) = wall_gap {
            let g = Check::new("wall_gap", "m", g).non_negative()?;
            out.wall.iter_mut().for_each(|r| r.gap = g);
        }
        Ok(out)
    }

    fn max_pair_gap(&self) -> f64 {
        self.pair.iter().map(|r| r.gap).fold(0.0, f64::max)
    }
}

/// A state to analyse: one entry per particle in every slice (SI units).
#[derive(Clone, Copy, Debug)]
pub struct State<'a> {
    /// The box (periodic axes use the minimum image).
    pub domain: &'a Domain,
    /// Stable particle ids (labels of clusters, keys of events).
    pub ids: &'a [u64],
    /// Species index of each particle (into the rules).
    pub species: &'a [u16],
    /// Centres, m.
    pub positions: &'a [Vec3],
    /// Contact radii, m.
    pub radii: &'a [f64],
    /// The walls, in the rules' order.
    pub walls: &'a [Wall],
}

impl<'a> State<'a> {
    /// The state of a particle set in `domain` with `walls`.
    pub fn of(domain: &'a Domain, particles: &'a ParticleSet, walls: &'a [Wall]) -> Self {
        Self {
            domain,
            ids: &particles.id,
            species: &particles.species,
            positions: &particles.x,
            radii: &particles.radius,
            walls,
        }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether there is no particle.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Checks lengths, finiteness and positivity against `rules`.
    fn validate(&self, rules: &BondRules) -> Result<()> {
        let n = self.len();
        for (what, len) in [
            ("ids", self.ids.len()),
            ("species", self.species.len()),
            ("radii", self.radii.len()),
        ] {
            if len != n {
                return Err(Error::Invalid {
                    parameter: what.into(),
                    reason: format!("{len} entries for {n} positions"),
                });
            }
        }
        if self.walls.len() != rules.n_walls {
            return Err(Error::Invalid {
                parameter: "walls".into(),
                reason: format!(
                    "{} walls, the rules have {}",
                    self.walls.len(),
                    rules.n_walls
                ),
            });
        }
        for i in 0..n {
            Check::new(&format!("radii[{i}]"), "m", self.radii[i]).positive()?;
            for k in 0..3 {
                Check::new(&format!("positions[{i}][{k}]"), "m", self.positions[i][k]).finite()?;
            }
            if self.species[i] as usize >= rules.n_species {
                return Err(Error::Invalid {
                    parameter: "species".into(),
                    reason: format!(
                        "particle {i} has species {}, the rules have {}",
                        self.species[i], rules.n_species
                    ),
                });
            }
        }
        Ok(())
    }
}

/// A particle–wall contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallBond {
    /// Particle index.
    pub particle: u32,
    /// Wall index.
    pub wall: u32,
    /// Surface gap D, m (negative: overlap).
    pub gap: f64,
    /// Unit normal from the particle towards the wall.
    pub normal: Vec3,
}

/// The contact graph of a state.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ContactGraph {
    /// Number of particles.
    pub n: usize,
    /// Particle pairs (i < j, indices), sorted.
    pub pairs: Vec<[u32; 2]>,
    /// Their surface gaps D, m.
    pub gaps: Vec<f64>,
    /// Their centre–centre distances (minimum image), m.
    pub distances: Vec<f64>,
    /// Particle–wall contacts, sorted by particle then wall.
    pub walls: Vec<WallBond>,
}

/// The contact graph of `state` under `rules` (rule in the module documentation).
pub fn contact_graph(state: &State<'_>, rules: &BondRules) -> Result<ContactGraph> {
    state.validate(rules)?;
    let n = state.len();
    let mut graph = ContactGraph {
        n,
        ..Default::default()
    };
    if n == 0 {
        return Ok(graph);
    }
    let r_min = state.radii.iter().cloned().fold(f64::INFINITY, f64::min);
    let r_max = state.radii.iter().cloned().fold(0.0, f64::max);
    // the list covers every centre distance below a_i + a_j + range + skin
    let range = rules.max_pair_gap() + TOUCH_TOLERANCE * 2.0 * r_max;
    let mut list = NeighborList::new(1e-3 * r_min)?;
    list.build(state.domain, state.positions, state.radii, range)?;
    for i in 0..n {
        let (xi, ai, si) = (
            state.positions[i],
            state.radii[i],
            state.species[i] as usize,
        );
        for &j in list.neighbors(i) {
            let j = j as usize;
            if j <= i {
                continue;
            }
            let aj = state.radii[j];
            let r = state.domain.minimum_image(state.positions[j] - xi).norm();
            let gap = r - ai - aj;
            let rule = rules.pair(si, state.species[j] as usize);
            if gap <= rule.gap + TOUCH_TOLERANCE * (ai + aj) {
                graph.pairs.push([i as u32, j as u32]);
                graph.gaps.push(gap);
                graph.distances.push(r);
            }
        }
    }
    let mut scratch: Vec<WallContact> = Vec::new();
    for i in 0..n {
        let (xi, ai, si) = (
            state.positions[i],
            state.radii[i],
            state.species[i] as usize,
        );
        for (w, wall) in state.walls.iter().enumerate() {
            let limit = rules.wall(si, w).gap + TOUCH_TOLERANCE * ai;
            wall.contacts(&xi, ai + 2.0 * limit + 1e-3 * ai, &mut scratch);
            let closest = scratch
                .iter()
                .min_by(|a, b| a.distance.total_cmp(&b.distance));
            if let Some(c) = closest
                && c.distance - ai <= limit
            {
                graph.walls.push(WallBond {
                    particle: i as u32,
                    wall: w as u32,
                    gap: c.distance - ai,
                    normal: c.normal,
                });
            }
        }
    }
    Ok(graph)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::walls::WallShape;

    fn floor() -> Wall {
        Wall::new(
            "floor",
            WallShape::Plane {
                point: Vec3::zeros(),
                normal: Vec3::z(),
            },
        )
        .unwrap()
    }

    #[test]
    fn touching_overlapping_and_bonded_pairs_across_a_periodic_face() {
        let domain = Domain::new(Vec3::zeros(), Vec3::repeat(20.0), [true, false, false]).unwrap();
        // 0–1 touch across the periodic x face, 1–2 overlap, 2–3 at a gap of 0.05, 3–4 apart
        let x = [
            Vec3::new(0.5, 10.0, 10.0),
            Vec3::new(18.5, 10.0, 10.0),
            Vec3::new(16.6, 10.0, 10.0),
            Vec3::new(14.55, 10.0, 10.0),
            Vec3::new(11.0, 10.0, 10.0),
        ];
        let radii = [1.0; 5];
        let ids = [10, 11, 12, 13, 14];
        let species = [0; 5];
        let walls = [];
        let state = State {
            domain: &domain,
            ids: &ids,
            species: &species,
            positions: &x,
            radii: &radii,
            walls: &walls,
        };
        let g = contact_graph(&state, &BondRules::uniform(0, 0.0, 0.0).unwrap()).unwrap();
        assert_eq!(g.pairs, vec![[0, 1], [1, 2]]);
        assert!(g.gaps[0].abs() < 1e-12 && (g.gaps[1] + 0.1).abs() < 1e-12);
        assert!((g.distances[0] - 2.0).abs() < 1e-12);
        let g = contact_graph(&state, &BondRules::uniform(0, 0.1, 0.0).unwrap()).unwrap();
        assert_eq!(g.pairs, vec![[0, 1], [1, 2], [2, 3]]);
        assert!((g.gaps[2] - 0.05).abs() < 1e-12);
    }

    #[test]
    fn wall_contacts_use_the_wall_gap() {
        let domain = Domain::new(Vec3::zeros(), Vec3::repeat(20.0), [false; 3]).unwrap();
        let x = [
            Vec3::new(5.0, 5.0, 0.9),
            Vec3::new(10.0, 5.0, 1.2),
            Vec3::new(15.0, 5.0, 3.0),
        ];
        let (radii, ids, species) = ([1.0; 3], [0, 1, 2], [0; 3]);
        let walls = [floor()];
        let state = State {
            domain: &domain,
            ids: &ids,
            species: &species,
            positions: &x,
            radii: &radii,
            walls: &walls,
        };
        let g = contact_graph(&state, &BondRules::uniform(1, 0.0, 0.5).unwrap()).unwrap();
        assert_eq!(g.walls.len(), 2);
        assert_eq!((g.walls[0].particle, g.walls[1].particle), (0, 1));
        assert!((g.walls[0].gap + 0.1).abs() < 1e-12 && (g.walls[1].gap - 0.2).abs() < 1e-12);
        assert!((g.walls[0].normal - Vec3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
    }

    #[test]
    fn bad_input_names_the_parameter() {
        let domain = Domain::new(Vec3::zeros(), Vec3::repeat(20.0), [false; 3]).unwrap();
        let x = [Vec3::new(5.0, 5.0, 5.0)];
        let state = State {
            domain: &domain,
            ids: &[0],
            species: &[0],
            positions: &x,
            radii: &[-1.0],
            walls: &[],
        };
        let e = contact_graph(&state, &BondRules::uniform(0, 0.0, 0.0).unwrap()).unwrap_err();
        assert!(e.to_string().contains("radii[0]"), "{e}");
        let e = BondRules::uniform(0, -1e-9, 0.0).unwrap_err();
        assert!(e.to_string().contains("bond_gap") && e.to_string().contains(">= 0 m"));
    }
}
