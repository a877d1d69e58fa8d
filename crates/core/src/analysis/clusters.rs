//! Clusters and the attached set (SPEC §8).
//!
//! Clusters are the connected components of the particle contact graph (union–find).
//! A cluster is labelled by the smallest particle id it holds, so labels depend neither on
//! the storage order of the particles nor on the thread count. A particle is *attached*
//! when it touches a wall or is linked to one through a chain of particle contacts: every
//! member of a cluster with at least one wall contact is attached.

use super::contacts::ContactGraph;
use crate::error::{Error, Result};

/// Clusters of a contact graph.
#[derive(Clone, Debug, PartialEq)]
pub struct Clusters {
    /// Label of each particle's cluster: the smallest id among its members.
    pub label: Vec<u64>,
    /// Every cluster (isolated particles included) as (label, size), by ascending label.
    pub sizes: Vec<(u64, usize)>,
    /// Whether each particle is attached (in contact with a wall or chained to one).
    pub attached: Vec<bool>,
}

impl Clusters {
    /// Number of attached particles.
    pub fn n_attached(&self) -> usize {
        self.attached.iter().filter(|&&a| a).count()
    }

    /// Number of clusters of two particles or more (isolated particles are not counted).
    pub fn n_clusters(&self) -> usize {
        self.sizes.iter().filter(|(_, s)| *s >= 2).count()
    }
}

fn find(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        let up = parent[parent[i as usize] as usize];
        parent[i as usize] = up; // path halving
        i = up;
    }
    i
}

/// Connected components of `graph`, labelled by the smallest of `ids` (one id per
/// particle, all distinct).
pub fn clusters(ids: &[u64], graph: &ContactGraph) -> Result<Clusters> {
    let n = graph.n;
    if ids.len() != n {
        return Err(Error::Invalid {
            parameter: "ids".into(),
            reason: format!("{} ids for {n} particles", ids.len()),
        });
    }
    let mut parent: Vec<u32> = (0..n as u32).collect();
    for &[i, j] in &graph.pairs {
        let (ri, rj) = (find(&mut parent, i), find(&mut parent, j));
        if ri != rj {
            // the root always holds the smallest id of its component
            if ids[ri as usize] < ids[rj as usize] {
                parent[rj as usize] = ri;
            } else {
                parent[ri as usize] = rj;
            }
        }
    }
    let roots: Vec<u32> = (0..n as u32).map(|i| find(&mut parent, i)).collect();
    let mut wall_root = vec![false; n];
    for b in &graph.walls {
        wall_root[roots[b.particle as usize] as usize] = true;
    }
    let label: Vec<u64> = roots.iter().map(|&r| ids[r as usize]).collect();
    let attached = roots.iter().map(|&r| wall_root[r as usize]).collect();
    let mut size = vec![0usize; n];
    for &r in &roots {
        size[r as usize] += 1;
    }
    let mut sizes: Vec<(u64, usize)> = (0..n)
        .filter(|&r| size[r] > 0)
        .map(|r| (ids[r], size[r]))
        .collect();
    sizes.sort_unstable();
    Ok(Clusters {
        label,
        sizes,
        attached,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec3;
    use crate::analysis::contacts::WallBond;

    fn graph(n: usize, pairs: &[[u32; 2]], walls: &[u32]) -> ContactGraph {
        ContactGraph {
            n,
            pairs: pairs.to_vec(),
            gaps: vec![0.0; pairs.len()],
            distances: vec![0.0; pairs.len()],
            walls: walls
                .iter()
                .map(|&p| WallBond {
                    particle: p,
                    wall: 0,
                    gap: 0.0,
                    normal: Vec3::z(),
                })
                .collect(),
        }
    }

    /// A chain 0–1–2 touching the wall through 0, a free pair 3–4, a single 5 on the wall,
    /// a free single 6.
    #[test]
    fn chain_pair_and_single() {
        let g = graph(7, &[[0, 1], [1, 2], [3, 4]], &[0, 5]);
        let ids = [7, 3, 9, 8, 2, 5, 6];
        let c = clusters(&ids, &g).unwrap();
        assert_eq!(c.label, vec![3, 3, 3, 2, 2, 5, 6]);
        assert_eq!(c.sizes, vec![(2, 2), (3, 3), (5, 1), (6, 1)]);
        assert_eq!(
            c.attached,
            vec![true, true, true, false, false, true, false]
        );
        assert_eq!((c.n_attached(), c.n_clusters()), (4, 2));
    }

    /// Same components whatever the order in which particles are stored.
    #[test]
    fn labels_independent_of_storage_order() {
        let ids = [7u64, 3, 9, 8, 2, 5, 6];
        let c = clusters(&ids, &graph(7, &[[0, 1], [1, 2], [3, 4]], &[0, 5])).unwrap();
        // reverse the storage: particle k moves to 6 - k
        let rev: Vec<u64> = ids.iter().rev().cloned().collect();
        let r = |k: u32| 6 - k;
        let g = graph(
            7,
            &[[r(1), r(0)], [r(2), r(1)], [r(4), r(3)]],
            &[r(5), r(0)],
        );
        let d = clusters(&rev, &g).unwrap();
        let back: Vec<u64> = d.label.iter().rev().cloned().collect();
        assert_eq!(back, c.label);
        assert_eq!(d.sizes, c.sizes);
    }
}
