//! Overlap checks for particles added by the user: centres hashed into cubic cells at
//! least one contact distance wide, so that each new sphere is compared only with the
//! spheres in the 27 cells around it (periodic images through the domain's periodic
//! axes). Checking M new particles against N existing ones is O(N + M).

use std::collections::HashMap;

use crate::Vec3;
use crate::domain::Domain;

/// Spheres (centre, radius) hashed by cell.
pub struct CentreHash<'a> {
    domain: &'a Domain,
    /// Cell side, m (≥ the largest contact distance 2 a_max).
    cell: f64,
    /// Cells per axis (for the periodic wrap).
    cells: [i64; 3],
    map: HashMap<[i64; 3], Vec<(Vec3, f64)>>,
}

impl<'a> CentreHash<'a> {
    /// An empty hash for spheres of radius at most `max_radius` (m) in `domain`.
    pub fn new(domain: &'a Domain, max_radius: f64) -> Self {
        let span = domain.hi - domain.lo;
        let cell = (2.0 * max_radius).max(span.max() * 1e-9);
        let cells = [0, 1, 2].map(|k| ((span[k] / cell).floor() as i64).max(1));
        Self {
            domain,
            cell,
            cells,
            map: HashMap::new(),
        }
    }

    fn key(&self, x: &Vec3) -> [i64; 3] {
        [0, 1, 2].map(|k| {
            let c = ((x[k] - self.domain.lo[k]) / self.cell).floor() as i64;
            c.clamp(0, self.cells[k] - 1)
        })
    }

    /// Adds a sphere.
    pub fn insert(&mut self, x: Vec3, radius: f64) {
        let key = self.key(&x);
        self.map.entry(key).or_default().push((x, radius));
    }

    /// The first hashed sphere that overlaps the sphere (x, radius) by more than
    /// `tolerance` times the smaller radius: (its overlap, the allowed overlap), m.
    pub fn first_overlap(&self, x: &Vec3, radius: f64, tolerance: f64) -> Option<(f64, f64)> {
        let centre = self.key(x);
        let mut seen: Vec<[i64; 3]> = Vec::with_capacity(27);
        for di in -1..=1 {
            for dj in -1..=1 {
                for dk in -1..=1 {
                    let mut key = [centre[0] + di, centre[1] + dj, centre[2] + dk];
                    let mut inside = true;
                    for ((c, n), periodic) in
                        key.iter_mut().zip(self.cells).zip(self.domain.periodic)
                    {
                        if periodic {
                            *c = c.rem_euclid(n);
                        } else if *c < 0 || *c >= n {
                            inside = false;
                        }
                    }
                    if !inside || seen.contains(&key) {
                        continue;
                    }
                    seen.push(key);
                    for (y, b) in self.map.get(&key).into_iter().flatten() {
                        let gap = self.domain.minimum_image(y - x).norm() - radius - b;
                        let allowed = tolerance * radius.min(*b);
                        if gap < -allowed {
                            return Some((-gap, allowed));
                        }
                    }
                }
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The hash finds exactly the overlaps a brute-force check finds, periodic images
    /// included, on a random cloud.
    #[test]
    fn finds_the_same_overlaps_as_brute_force() {
        let d = Domain::new(Vec3::zeros(), Vec3::new(1.0, 0.5, 0.3), [true, false, true]).unwrap();
        let mut state = 7u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let spheres: Vec<(Vec3, f64)> = (0..400)
            .map(|_| {
                let x = Vec3::new(next(), 0.5 * next(), 0.3 * next());
                (x, 0.01 + 0.02 * next())
            })
            .collect();
        let mut hash = CentreHash::new(&d, 0.03);
        let mut found = 0;
        for (k, (x, a)) in spheres.iter().enumerate() {
            let brute = spheres[..k]
                .iter()
                .any(|(y, b)| d.minimum_image(y - x).norm() - a - b < -0.01 * a.min(*b));
            assert_eq!(
                hash.first_overlap(x, *a, 0.01).is_some(),
                brute,
                "sphere {k}"
            );
            found += usize::from(brute);
            hash.insert(*x, *a);
        }
        // both outcomes occur (the cloud is neither sparse nor jammed)
        assert!(found > 20 && found < 380, "{found} of 400 overlap");
    }
}
