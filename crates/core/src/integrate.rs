//! Time integration (SPEC §1.5): velocity Verlet for translation and rotation, and the
//! implicit treatment of the squeeze-film damper so the step is set by contact
//! stiffness, not by lubrication.
//!
//! Lubrication is split symmetrically around the drift: after each half kick of
//! velocity Verlet the damper acts for half a step, so the drift moves particles with
//! the damped velocity. For each lubricated pair, swept in a fixed order (Gauss–Seidel,
//! as in Vázquez-Quesada & Ellero's semi-implicit scheme), the relative normal velocity
//! u obeys du/dt = a − (c/m*) u over the half step h, with a the relative normal
//! acceleration from all other forces and c the damper coefficient; its exact solution
//! u(h) = a m*/c + (u₀ − a m*/c) e^{−ch/m*} is imposed by an equal and opposite
//! impulse. It is unconditionally stable, reaches the quasi-steady squeeze-film speed
//! a m*/c when c h/m* ≫ 1, and conserves momentum exactly.

use crate::Vec3;
use crate::forces::ParticleOutput;
use crate::particles::ParticleSet;

/// Drift: x += v dt.
pub fn drift(p: &mut ParticleSet, dt: f64) {
    for i in 0..p.len() {
        p.x[i] += p.v[i] * dt;
    }
}

/// Half kick of velocity Verlet with the current forces and torques over dt/2.
pub fn half_kick(p: &mut ParticleSet, dt: f64) {
    for i in 0..p.len() {
        p.v[i] += p.f[i] * (0.5 * dt / p.mass[i]);
        p.w[i] += p.t[i] * (0.5 * dt / p.inertia[i]);
    }
}

/// The implicit (exact-exponential) lubrication update over a time `h` (half a step),
/// the velocities having just received the kick of the other forces over `h`; pairs
/// taken in particle order then in the order the force loop listed them (deterministic).
pub fn lubricate(p: &mut ParticleSet, outputs: &[ParticleOutput], h: f64) {
    for (a, out) in outputs.iter().enumerate() {
        for lp in &out.lubricated {
            let n = lp.normal;
            let (inv_a, vb, fb, inv_b) = if lp.other == usize::MAX {
                (1.0 / p.mass[a], Vec3::zeros(), Vec3::zeros(), 0.0)
            } else {
                let b = lp.other;
                (1.0 / p.mass[a], p.v[b], p.f[b], 1.0 / p.mass[b])
            };
            let m_eff = 1.0 / (inv_a + inv_b);
            let u_now = (p.v[a] - vb).dot(&n);
            let accel = (p.f[a] * inv_a - fb * inv_b).dot(&n);
            let x = lp.coefficient * h / m_eff;
            // velocity before the kick of the other forces over h
            let u0 = u_now - accel * h;
            let steady = accel * m_eff / lp.coefficient;
            let u_new = steady + (u0 - steady) * (-x).exp();
            let impulse = m_eff * (u_new - u_now);
            p.v[a] += n * (impulse * inv_a);
            if lp.other != usize::MAX {
                p.v[lp.other] -= n * (impulse * inv_b);
            }
        }
    }
}
