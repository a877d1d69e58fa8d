//! Rolling friction: a constant directional torque (SPEC §1.3), LIGGGHTS'
//! `rolling_friction cdt`, regularised near rest.
//!
//! M_r = −μ_r k_n δ R* ŵ on particle i (−M_r on j), with ŵ = ω_s / max(|ω_s|, ω_reg) and
//! ω_s = ω_rel − (ω_rel · n) n the relative angular velocity ω_rel = ω_i − ω_j projected
//! into the shear plane (spin about n is not resisted). Above ω_reg, ŵ is the unit
//! vector of SPEC §1.3; below, the torque falls linearly to zero, a viscous damper of
//! coefficient μ_r k_n δ R*/ω_reg. Without it a constant torque flips sign every step at
//! rest (chatter): it changes ω_rel by M dt/I* per step, more than ω_rel itself when
//! |ω_rel| < M dt/I*. [`default_regularisation`] picks ω_reg from that scale.
//! The price: under a steady external torque M_ext below the threshold μ_r k_n δ R* the
//! pair creeps at ω_s = ω_reg M_ext/(μ_r k_n δ R*) instead of resting.

use crate::Vec3;

/// The linear (viscous) range of [`default_regularisation`] makes the explicit update of
/// ω_rel by the rolling torque remove at most this fraction of ω_rel per step.
const DAMPING_PER_STEP: f64 = 0.5;

/// Rolling-friction torque on particle i (N m; −that on j), SPEC §1.3:
/// −μ_r k_n δ R* ω_s / max(|ω_s|, ω_reg).
///
/// `w_rel` = ω_i − ω_j (rad/s), `n` the unit contact normal, `mu_r` the rolling friction
/// coefficient, `normal_elastic` the elastic normal force k_n δ (N, clipped at 0), `r_eff`
/// R* (m), `w_reg` the regularisation ω_reg ≥ 0 (rad/s). Zero when ω_s = 0.
#[inline]
pub fn rolling_torque(
    w_rel: &Vec3,
    n: &Vec3,
    mu_r: f64,
    normal_elastic: f64,
    r_eff: f64,
    w_reg: f64,
) -> Vec3 {
    let shear = w_rel - w_rel.dot(n) * n;
    let scale = shear.norm().max(w_reg);
    if scale > 0.0 {
        shear * (-mu_r * normal_elastic.max(0.0) * r_eff / scale)
    } else {
        Vec3::zeros()
    }
}

/// Regularisation ω_reg = μ_r k_n δ R* dt / (½ I*) (rad/s): the relative angular velocity
/// that the full rolling torque would change by 2× in one step `dt` (s). Below it the
/// linear law removes at most half of ω_rel per explicit step, so ω_rel decays without
/// changing sign. I* = I_i I_j/(I_i + I_j) is the effective moment of inertia (kg m²;
/// I_i = 2/5 m_i a_i², I* = I_i for a wall).
#[inline]
pub fn default_regularisation(
    mu_r: f64,
    normal_elastic: f64,
    r_eff: f64,
    inertia_eff: f64,
    dt: f64,
) -> f64 {
    mu_r * normal_elastic.max(0.0) * r_eff * dt / (DAMPING_PER_STEP * inertia_eff)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    // μ_r = 0.5 (study 1), k_n δ = 1e-7 N, R* = 1.05 µm: full torque 5.25e-14 N m.
    const MU_R: f64 = 0.5;
    const F: f64 = 1e-7;
    const R: f64 = 1.05e-6;
    const FULL: f64 = MU_R * F * R;

    #[test]
    fn full_torque_opposes_shear_rotation() {
        let n = Vec3::new(0.0, 0.0, 1.0);
        // Shear part (3, −4, 0) rad/s, spin 7 rad/s about n, ω_reg = 1e-3 ≪ 5 rad/s.
        let w_rel = Vec3::new(3.0, -4.0, 7.0);
        let m = rolling_torque(&w_rel, &n, MU_R, F, R, 1e-3);
        // Tolerance 1e-14: rounding only.
        assert_relative_eq!(m.norm(), FULL, max_relative = 1e-14);
        assert_relative_eq!(m, -FULL * Vec3::new(0.6, -0.8, 0.0), max_relative = 1e-14);
        assert_eq!(m.dot(&n), 0.0);
        // Independent of the speed above ω_reg, and of a tilted normal's spin part.
        let m2 = rolling_torque(&(100.0 * w_rel), &n, MU_R, F, R, 1e-3);
        assert_relative_eq!(m2, m, max_relative = 1e-14);
        let tilted = Vec3::new(1.0, 1.0, 1.0).normalize();
        let m3 = rolling_torque(&(w_rel + 9.0 * tilted), &tilted, MU_R, F, R, 1e-3);
        assert!(m3.dot(&tilted).abs() < 1e-14 * FULL);
        assert_relative_eq!(m3.norm(), FULL, max_relative = 1e-14);
        // Pure spin about n: no rolling torque; a pair in tension: none either.
        assert_eq!(
            rolling_torque(&(5.0 * n), &n, MU_R, F, R, 1e-3),
            Vec3::zeros()
        );
        assert_eq!(rolling_torque(&w_rel, &n, MU_R, -F, R, 1e-3).norm(), 0.0);
        assert_eq!(
            rolling_torque(&Vec3::zeros(), &n, MU_R, F, R, 0.0),
            Vec3::zeros()
        );
    }

    #[test]
    fn linear_below_the_regularisation() {
        let n = Vec3::new(0.0, 1.0, 0.0);
        let w_reg = 2.0;
        let dir = Vec3::new(1.0, 0.0, 0.0);
        for w in [0.01, 0.5, 1.0, 1.999] {
            let m = rolling_torque(&(w * dir), &n, MU_R, F, R, w_reg);
            // −(μ_r k_nδ R*/ω_reg) ω: tolerance 1e-14, rounding only.
            assert_relative_eq!(m, -FULL * w / w_reg * dir, max_relative = 1e-14);
        }
        // Continuous at ω_reg and constant above.
        let at = rolling_torque(&(w_reg * dir), &n, MU_R, F, R, w_reg);
        assert_relative_eq!(at, -FULL * dir, max_relative = 1e-14);
        let above = rolling_torque(&(3.0 * w_reg * dir), &n, MU_R, F, R, w_reg);
        assert_relative_eq!(above, -FULL * dir, max_relative = 1e-14);
    }

    #[test]
    fn default_regularisation_stops_chatter() {
        // A sphere (a = 2.1 µm, ρ = 1000 kg/m³) rolling on a wall, ω = 1 rad/s initially:
        // explicit updates with the regularised torque reach rest without changing sign,
        // while the unregularised constant torque flips it every step once near rest.
        let a: f64 = 2.1e-6;
        let mass = 1000.0 * 4.0 / 3.0 * std::f64::consts::PI * a.powi(3);
        let inertia = 0.4 * mass * a * a;
        let dt = 1e-9;
        let n = Vec3::new(0.0, 0.0, -1.0);
        let w_reg = default_regularisation(MU_R, F, a, inertia, dt);
        // I = 2/5 · 3.8792386e-14 kg · 4.41e-12 m² = 6.8429769e-26 kg m²;
        // ω_reg = 0.5·1e-7·2.1e-6·1e-9 / (0.5 · 6.8429769e-26) = 3068.8398 rad/s
        // (tolerance 1e-7: 8 digits by hand). So stiff is the torque at this step that
        // it stops any realistic rolling within a few steps.
        assert_relative_eq!(w_reg, 3068.8398, max_relative = 1e-7);
        let run = |reg: f64| {
            let mut w = Vec3::new(0.0, 1.0, 0.0);
            let mut flips = 0;
            for _ in 0..1000 {
                let before = w.y;
                w += rolling_torque(&w, &n, MU_R, F, a, reg) * dt / inertia;
                if w.y * before < 0.0 {
                    flips += 1;
                }
            }
            (flips, w.y)
        };
        let (flips, w) = run(w_reg);
        assert_eq!(flips, 0);
        assert!((0.0..1e-12).contains(&w), "{w}");
        let (flips, _) = run(0.0);
        assert!(flips > 100, "{flips}");
    }
}
