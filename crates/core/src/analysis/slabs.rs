//! Profiles in slabs along an axis (SPEC §8: slabs of 5 µm along the flow): mean contact
//! distance (centre–centre) of the contacts whose midpoint lies in the slab, mean
//! coordination of the particles whose centre lies in it, and the solid fraction
//! Σ V(sphere ∩ slab) / (A · w) with the exact spherical-cap volumes
//! ([`super::volumes::sphere_slab_volume`]) over the cross-section A (the box's, or given).
//! Spheres are imaged across a periodic face along the axis; across the cross-section
//! every sphere counts whole (periodic sides, or particles inside the walls).

use super::volumes::sphere_slab_volume;
use crate::Vec3;
use crate::domain::Domain;
use crate::error::{Check, Error, Result};

/// Default slab width (SPEC §8), m.
pub const DEFAULT_WIDTH: f64 = 5e-6;

/// Where the slabs are.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlabSpec {
    /// Axis (0 = x, 1 = y, 2 = z).
    pub axis: usize,
    /// Start of the first slab, m.
    pub lo: f64,
    /// End of the last slab, m (the last slab is narrower when hi − lo is not a multiple
    /// of the width).
    pub hi: f64,
    /// Slab width, m.
    pub width: f64,
    /// Cross-section area, m² (None: the domain's, normal to the axis).
    pub area: Option<f64>,
}

/// Profiles, one entry per slab (NaN where a slab holds no contact or no particle).
#[derive(Clone, Debug, PartialEq)]
pub struct SlabProfiles {
    /// Slab centres, m.
    pub centre: Vec<f64>,
    /// Lower edges, m.
    pub lower: Vec<f64>,
    /// Upper edges, m.
    pub upper: Vec<f64>,
    /// Mean centre–centre distance of the contacts with their midpoint in the slab, m.
    pub contact_distance: Vec<f64>,
    /// Mean coordination of the particles with their centre in the slab.
    pub coordination: Vec<f64>,
    /// Solid volume fraction.
    pub solid_fraction: Vec<f64>,
    /// Contacts counted per slab.
    pub n_contacts: Vec<usize>,
    /// Particles counted per slab.
    pub n_particles: Vec<usize>,
}

/// The slab profiles of a state: `pairs` (particle indices) in contact and the
/// `coordination` of each particle, e.g. from a [`super::contacts::ContactGraph`].
pub fn slab_profiles(
    domain: &Domain,
    positions: &[Vec3],
    radii: &[f64],
    pairs: &[[u32; 2]],
    coordination: &[u32],
    spec: &SlabSpec,
) -> Result<SlabProfiles> {
    let n = positions.len();
    if radii.len() != n || coordination.len() != n {
        return Err(Error::Invalid {
            parameter: "slab profiles".into(),
            reason: format!(
                "{} radii and {} coordinations for {n} positions",
                radii.len(),
                coordination.len()
            ),
        });
    }
    if spec.axis > 2 {
        return Err(Error::OutOfRange {
            parameter: "axis".into(),
            unit: "1",
            value: spec.axis as f64,
            valid: "0, 1 or 2".into(),
        });
    }
    let width = Check::new("width", "m", spec.width).positive()?;
    let lo = Check::new("lo", "m", spec.lo).finite()?;
    let hi = Check::new("hi", "m", spec.hi).finite()?;
    if hi <= lo {
        return Err(Error::Invalid {
            parameter: "hi".into(),
            reason: format!("need lo < hi (m), got lo = {lo:e}, hi = {hi:e}"),
        });
    }
    let k = spec.axis;
    let l = domain.lengths();
    let area = match spec.area {
        Some(a) => Check::new("area", "m^2", a).positive()?,
        None => l[(k + 1) % 3] * l[(k + 2) % 3],
    };
    let slabs = (((hi - lo) / width) * (1.0 - 1e-12)).ceil().max(1.0);
    // bounds, solid fraction, coordination and contact distance sums per slab
    crate::memory::check("width (slabs)", slabs, 8.0 * 8.0)?;
    let count = slabs as usize;
    let lower: Vec<f64> = (0..count).map(|s| lo + s as f64 * width).collect();
    let upper: Vec<f64> = (0..count)
        .map(|s| (lo + (s + 1) as f64 * width).min(hi))
        .collect();
    let slab_of = |z: f64| -> Option<usize> {
        if z < lo || z > hi {
            return None;
        }
        Some((((z - lo) / width).floor() as usize).min(count - 1))
    };
    let mut distance_sum = vec![0.0; count];
    let mut n_contacts = vec![0usize; count];
    for &[i, j] in pairs {
        let (i, j) = (i as usize, j as usize);
        if i >= n || j >= n {
            return Err(Error::Invalid {
                parameter: "pairs".into(),
                reason: format!("pair ({i}, {j}) out of range for {n} particles"),
            });
        }
        let d = domain.minimum_image(positions[j] - positions[i]);
        let mut mid = positions[i] + 0.5 * d;
        domain.wrap(&mut mid);
        if let Some(s) = slab_of(mid[k]) {
            distance_sum[s] += d.norm();
            n_contacts[s] += 1;
        }
    }
    let mut z_sum = vec![0.0; count];
    let mut n_particles = vec![0usize; count];
    let mut solid = vec![0.0; count];
    let shifts: &[f64] = if domain.periodic[k] {
        &[-l[k], 0.0, l[k]]
    } else {
        &[0.0]
    };
    for i in 0..n {
        let (z, r) = (positions[i][k], radii[i]);
        Check::new(&format!("radii[{i}]"), "m", r).positive()?;
        if let Some(s) = slab_of(z) {
            z_sum[s] += coordination[i] as f64;
            n_particles[s] += 1;
        }
        for &shift in shifts {
            let zc = z + shift;
            let first = (((zc - r - lo) / width).floor().max(0.0)) as usize;
            for s in first..count {
                if lower[s] >= zc + r {
                    break;
                }
                solid[s] += sphere_slab_volume(r, lower[s] - zc, upper[s] - zc);
            }
        }
    }
    let mean = |sum: &[f64], n: &[usize]| -> Vec<f64> {
        sum.iter()
            .zip(n)
            .map(|(s, &c)| if c > 0 { s / c as f64 } else { f64::NAN })
            .collect()
    };
    Ok(SlabProfiles {
        centre: lower
            .iter()
            .zip(&upper)
            .map(|(a, b)| 0.5 * (a + b))
            .collect(),
        contact_distance: mean(&distance_sum, &n_contacts),
        coordination: mean(&z_sum, &n_particles),
        solid_fraction: solid
            .iter()
            .zip(lower.iter().zip(&upper))
            .map(|(v, (a, b))| v / (area * (b - a)))
            .collect(),
        n_contacts,
        n_particles,
        lower,
        upper,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::contacts::{BondRules, State, contact_graph};
    use crate::analysis::coordination::coordination;

    /// A periodic FCC packing of touching spheres (diameter d, lattice constant
    /// a = d √2, 4 × 4 × 4 cells) with slabs one lattice constant wide (5 µm, the default):
    /// coordination 12 everywhere, contact distance d and solid fraction π/(3√2) in every
    /// slab. The slab width is commensurate with the lattice (the structure repeats every
    /// a/2 along z), so each slab holds whole periods and the expected values are exact:
    /// tolerance 1e-12 (rounding).
    #[test]
    fn fcc_packing_profiles() {
        let a = DEFAULT_WIDTH;
        let d = a / 2f64.sqrt();
        let cells = 4;
        let side = cells as f64 * a;
        let domain = Domain::new(Vec3::zeros(), Vec3::repeat(side), [true; 3]).unwrap();
        let basis = [
            [0.0, 0.0, 0.0],
            [0.5, 0.5, 0.0],
            [0.5, 0.0, 0.5],
            [0.0, 0.5, 0.5],
        ];
        let mut x = Vec::new();
        for i in 0..cells {
            for j in 0..cells {
                for k in 0..cells {
                    for b in basis {
                        let c = Vec3::new(i as f64 + b[0], j as f64 + b[1], k as f64 + b[2]);
                        x.push((c + Vec3::repeat(0.25)) * a);
                    }
                }
            }
        }
        let n = x.len();
        let radii = vec![d / 2.0; n];
        let ids: Vec<u64> = (0..n as u64).collect();
        let species = vec![0u16; n];
        let state = State {
            domain: &domain,
            ids: &ids,
            species: &species,
            positions: &x,
            radii: &radii,
            walls: &[],
        };
        let g = contact_graph(&state, &BondRules::uniform(0, 0.0, 0.0).unwrap()).unwrap();
        let z = coordination(&g);
        assert!(z.iter().all(|&c| c == 12));
        assert_eq!(g.pairs.len(), 6 * n);
        let spec = SlabSpec {
            axis: 2,
            lo: 0.0,
            hi: side,
            width: DEFAULT_WIDTH,
            area: None,
        };
        let p = slab_profiles(&domain, &x, &radii, &g.pairs, &z, &spec).unwrap();
        assert_eq!(p.centre.len(), cells);
        let phi = std::f64::consts::PI / (3.0 * 2f64.sqrt());
        for s in 0..cells {
            assert!((p.coordination[s] - 12.0).abs() < 1e-12);
            assert!((p.contact_distance[s] / d - 1.0).abs() < 1e-12);
            assert!(
                (p.solid_fraction[s] / phi - 1.0).abs() < 1e-12,
                "{}",
                p.solid_fraction[s]
            );
            assert!((p.centre[s] - (s as f64 + 0.5) * a).abs() < 1e-18);
        }
        assert_eq!(p.n_contacts.iter().sum::<usize>(), 6 * n);
        // slabs half a lattice constant wide still hold whole periods (a/2)
        let half = slab_profiles(
            &domain,
            &x,
            &radii,
            &g.pairs,
            &z,
            &SlabSpec {
                width: a / 2.0,
                ..spec
            },
        )
        .unwrap();
        assert!(
            half.solid_fraction
                .iter()
                .all(|f| (f / phi - 1.0).abs() < 1e-12)
        );
    }

    #[test]
    fn bad_slab_parameters() {
        let domain = Domain::new(Vec3::zeros(), Vec3::repeat(1.0), [false; 3]).unwrap();
        let spec = SlabSpec {
            axis: 3,
            lo: 0.0,
            hi: 1.0,
            width: 0.1,
            area: None,
        };
        let e = slab_profiles(&domain, &[], &[], &[], &[], &spec).unwrap_err();
        assert!(e.to_string().contains("axis"));
        let e = slab_profiles(
            &domain,
            &[],
            &[],
            &[],
            &[],
            &SlabSpec {
                axis: 0,
                width: 0.0,
                ..spec
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("width") && e.to_string().contains("> 0 m"));
    }
}
