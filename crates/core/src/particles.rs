//! Particle storage, structure of arrays (DESIGN "Performance plan"): positions,
//! velocities, angular velocities, forces, torques, radius, mass, species and a stable id
//! per particle. Indices change when particles are sorted or deleted; ids never do.

use serde::{Deserialize, Serialize};

use crate::Vec3;

/// All particles of a simulation.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ParticleSet {
    /// Stable identifiers.
    pub id: Vec<u64>,
    /// Species index.
    pub species: Vec<u16>,
    /// Centre positions, m.
    pub x: Vec<Vec3>,
    /// Velocities, m/s.
    pub v: Vec<Vec3>,
    /// Angular velocities, rad/s.
    pub w: Vec<Vec3>,
    /// Forces of the current step, N.
    pub f: Vec<Vec3>,
    /// Torques of the current step, N m.
    pub t: Vec<Vec3>,
    /// Linear drag coefficient γ of the current step, kg/s: the fluid's velocity-dependent
    /// force −γ v left out of `f` (SPEC §5; [`crate::flow::FluidCoupling::add_forces`]),
    /// integrated exactly in the kicks (`crate::integrate`). 0 without a fluid.
    pub damping: Vec<f64>,
    /// Contact radii, m.
    pub radius: Vec<f64>,
    /// Masses, kg.
    pub mass: Vec<f64>,
    /// Moments of inertia, kg m².
    pub inertia: Vec<f64>,
    /// The id the next inserted particle gets.
    pub next_id: u64,
}

impl ParticleSet {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.id.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// Appends a particle at rest-free state `x`, `v`, `w`; returns its id.
    #[allow(clippy::too_many_arguments)]
    pub fn push(
        &mut self,
        species: u16,
        x: Vec3,
        v: Vec3,
        w: Vec3,
        radius: f64,
        mass: f64,
        inertia: f64,
    ) -> u64 {
        let id = self.next_id;
        self.next_id += 1;
        self.id.push(id);
        self.species.push(species);
        self.x.push(x);
        self.v.push(v);
        self.w.push(w);
        self.f.push(Vec3::zeros());
        self.t.push(Vec3::zeros());
        self.damping.push(0.0);
        self.radius.push(radius);
        self.mass.push(mass);
        self.inertia.push(inertia);
        id
    }

    /// Reorders every array by `order` (new index k holds old particle order[k]).
    pub fn permute(&mut self, order: &[u32]) {
        fn apply<T: Clone>(v: &mut Vec<T>, order: &[u32]) {
            let old = std::mem::take(v);
            v.extend(order.iter().map(|&k| old[k as usize].clone()));
        }
        apply(&mut self.id, order);
        apply(&mut self.species, order);
        apply(&mut self.x, order);
        apply(&mut self.v, order);
        apply(&mut self.w, order);
        apply(&mut self.f, order);
        apply(&mut self.t, order);
        apply(&mut self.damping, order);
        apply(&mut self.radius, order);
        apply(&mut self.mass, order);
        apply(&mut self.inertia, order);
    }

    /// Removes the particles for which `remove` is true, keeping the order of the rest.
    pub fn retain(&mut self, keep: &[bool]) {
        let order: Vec<u32> = (0..self.len() as u32)
            .filter(|&i| keep[i as usize])
            .collect();
        self.permute(&order);
    }

    /// The force on particle `i`, N: `f` and the fluid's linear drag −γ v at its current
    /// velocity (the integrator applies the drag at the velocities of the step).
    pub fn total_force(&self, i: usize) -> Vec3 {
        self.f[i] - self.damping[i] * self.v[i]
    }

    /// Total linear momentum, kg m/s.
    pub fn momentum(&self) -> Vec3 {
        self.v.iter().zip(&self.mass).map(|(v, m)| v * *m).sum()
    }

    /// Total kinetic energy, translational + rotational, J.
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.len())
            .map(|i| {
                0.5 * self.mass[i] * self.v[i].norm_squared()
                    + 0.5 * self.inertia[i] * self.w[i].norm_squared()
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_survive_permutation_and_removal() {
        let mut p = ParticleSet::default();
        for k in 0..4 {
            p.push(
                0,
                Vec3::new(k as f64, 0.0, 0.0),
                Vec3::zeros(),
                Vec3::zeros(),
                1.0,
                1.0,
                0.4,
            );
        }
        p.permute(&[3, 1, 2, 0]);
        assert_eq!(p.id, vec![3, 1, 2, 0]);
        assert_eq!(p.x[0].x, 3.0);
        p.retain(&[true, false, true, true]);
        assert_eq!(p.id, vec![3, 2, 0]);
        assert_eq!(
            p.push(
                0,
                Vec3::zeros(),
                Vec3::zeros(),
                Vec3::zeros(),
                1.0,
                1.0,
                0.4
            ),
            4
        );
    }

    #[test]
    fn momentum_and_energy() {
        let mut p = ParticleSet::default();
        p.push(
            0,
            Vec3::zeros(),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 2.0),
            1.0,
            2.0,
            0.5,
        );
        p.push(
            0,
            Vec3::zeros(),
            Vec3::new(-0.5, 0.0, 0.0),
            Vec3::zeros(),
            1.0,
            4.0,
            0.5,
        );
        assert_eq!(p.momentum(), Vec3::zeros());
        // the fluid's linear drag joins f at the current velocity: 0.5 − 2 × 1 = −1.5 N
        p.f[0] = Vec3::new(0.5, 0.0, 0.0);
        p.damping[0] = 2.0;
        assert_eq!(p.total_force(0), Vec3::new(-1.5, 0.0, 0.0));
        assert!((p.kinetic_energy() - (1.0 + 0.5 + 1.0)).abs() < 1e-15);
    }
}
