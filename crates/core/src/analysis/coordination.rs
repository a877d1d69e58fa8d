//! Coordination numbers (SPEC §8): the number of particle contacts of each particle
//! (wall contacts are not counted; they are in the graph's wall list) and their
//! distribution.

use super::contacts::ContactGraph;

/// Particle contacts of each particle.
pub fn coordination(graph: &ContactGraph) -> Vec<u32> {
    let mut z = vec![0u32; graph.n];
    for &[i, j] in &graph.pairs {
        z[i as usize] += 1;
        z[j as usize] += 1;
    }
    z
}

/// Fraction of particles with 0, 1, 2, … contacts (entry k: coordination k), up to the
/// largest coordination present; empty for no particles.
pub fn histogram(coordination: &[u32]) -> Vec<f64> {
    let Some(&max) = coordination.iter().max() else {
        return Vec::new();
    };
    let mut h = vec![0.0; max as usize + 1];
    for &z in coordination {
        h[z as usize] += 1.0;
    }
    let n = coordination.len() as f64;
    h.iter_mut().for_each(|x| *x /= n);
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn star_and_pair() {
        // a star 0–{1,2,3} and a pair 4–5, a single 6
        let g = ContactGraph {
            n: 7,
            pairs: vec![[0, 1], [0, 2], [0, 3], [4, 5]],
            gaps: vec![0.0; 4],
            distances: vec![0.0; 4],
            walls: vec![],
        };
        let z = coordination(&g);
        assert_eq!(z, vec![3, 1, 1, 1, 1, 1, 0]);
        let h = histogram(&z);
        assert_eq!(h.len(), 4);
        assert!((h[0] - 1.0 / 7.0).abs() < 1e-15 && (h[1] - 5.0 / 7.0).abs() < 1e-15);
        assert!(h[2] == 0.0 && (h[3] - 1.0 / 7.0).abs() < 1e-15);
        assert!(histogram(&[]).is_empty());
    }
}
