//! Tangential contact force with history: a Mindlin-type spring with viscous damping and
//! a Coulomb cap (SPEC §1.2), LIGGGHTS' `tangential_model_history`.
//!
//! The spring ξ (m) is the time integral of the relative tangential velocity v_t of the
//! contact point, kept per contact for the contact's lifetime and rotated into the
//! current tangent plane every step. F_t = −k_t ξ − γ_t v_t with k_t, γ_t from
//! [`super::hertz::HertzPair::tangential_coefficients`]; when |F_t| exceeds the cap μ F_n
//! the force is scaled to the cap and ξ reset to the spring that gives the capped force,
//! so the spring does not keep growing while sliding.
//!
//! Signs: n is the unit normal from particle i to particle j (for a wall, from the
//! particle's centre towards the wall); v_t is the velocity of i's contact point relative
//! to j's; the returned force acts on i, −F_t on j.

use crate::Vec3;

/// The Coulomb cap μ · max(F_n, 0) (N) of a normal contact force F_n (N, repulsive
/// positive): a contact in tension carries no friction.
pub fn coulomb_cap(friction: f64, normal_force: f64) -> f64 {
    friction * normal_force.max(0.0)
}

/// Relative velocity at the contact point of i relative to j (SPEC §1.2):
/// v_rel = (v_i − v_j) + (a_i' ω_i + a_j' ω_j) × n, with a' the distances from the centres
/// to the contact point (`arm_i`, `arm_j`; for a wall `w_j` = 0 and any arm).
///
/// Returns (v_rel · n, positive = approaching, i.e. the overlap rate; v_rel − (v_rel · n) n).
#[inline]
pub fn contact_velocity(
    v_i: &Vec3,
    v_j: &Vec3,
    w_i: &Vec3,
    w_j: &Vec3,
    arm_i: f64,
    arm_j: f64,
    n: &Vec3,
) -> (f64, Vec3) {
    let v_rel = (v_i - v_j) + (arm_i * w_i + arm_j * w_j).cross(n);
    let v_n = v_rel.dot(n);
    (v_n, v_rel - v_n * n)
}

/// Torques (N m) of a tangential force `f_t` on i (and −`f_t` on j) at the contact point:
/// M_i = a_i' n × F_t (SPEC §1.2) and M_j = (−a_j' n) × (−F_t) = a_j' n × F_t.
pub fn contact_torques(n: &Vec3, f_t: &Vec3, arm_i: f64, arm_j: f64) -> (Vec3, Vec3) {
    let m = n.cross(f_t);
    (arm_i * m, arm_j * m)
}

/// Advances the tangential spring ξ (the per-contact history, m) over one step `dt` (s)
/// and returns the tangential force on particle i (N), SPEC §1.2:
/// 1. ξ is projected onto the tangent plane of the current normal `normal` and rescaled
///    to its previous length (the history rotates with the contact);
/// 2. ξ += v_t dt;
/// 3. F_t = −k_t ξ − γ_t v_t;
/// 4. if |F_t| > `cap` (= μ F_n, see [`coulomb_cap`]) F_t is scaled to |F_t| = cap and
///    ξ = −(F_t + γ_t v_t)/k_t, so that the spring stops growing while sliding.
///
/// `k_t` > 0 (N/m) and `gamma_t` ≥ 0 (N s/m) from the current overlap; `v_t` tangential.
#[inline]
pub fn tangential_force(
    xi: &mut Vec3,
    normal: &Vec3,
    v_t: &Vec3,
    k_t: f64,
    gamma_t: f64,
    cap: f64,
    dt: f64,
) -> Vec3 {
    // 1. project and rescale to the previous length: one √ of the squared-length ratio
    let length2 = xi.norm_squared();
    let in_plane = *xi - xi.dot(normal) * normal;
    let in_plane2 = in_plane.norm_squared();
    let rescale = if in_plane2 > 0.0 {
        (length2 / in_plane2).sqrt()
    } else {
        0.0
    };
    // 2., 3.
    *xi = in_plane * rescale + v_t * dt;
    let force = -k_t * *xi - gamma_t * v_t;
    // 4. compared squared: the √ only for a sliding contact
    let magnitude2 = force.norm_squared();
    if magnitude2 <= cap * cap {
        return force;
    }
    let capped = force * (cap / magnitude2.sqrt());
    *xi = (capped + gamma_t * v_t) * (-1.0 / k_t);
    capped
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const DT: f64 = 1e-9;
    const K_T: f64 = 100.0;
    const GAMMA_T: f64 = 4e-7;

    #[test]
    fn sticking_spring_is_not_capped() {
        let n = Vec3::new(0.0, 0.0, 1.0);
        let mut xi = Vec3::new(1e-10, -2e-10, 0.0);
        let v_t = Vec3::new(1e-3, 2e-3, 0.0);
        // ξ = (1e-10 + 1e-12, −2e-10 + 2e-12, 0); F = −100 ξ − 4e-7 v_t.
        let f = tangential_force(&mut xi, &n, &v_t, K_T, GAMMA_T, 1.0, DT);
        let expected_xi = Vec3::new(1.01e-10, -1.98e-10, 0.0);
        let expected = -K_T * expected_xi - GAMMA_T * v_t;
        // Tolerance 1e-14: a few roundings of sums of O(1) terms.
        assert_relative_eq!(xi, expected_xi, max_relative = 1e-14);
        assert_relative_eq!(f, expected, max_relative = 1e-14);
        assert_relative_eq!(f, Vec3::new(-1.05e-8, 1.9e-8, 0.0), max_relative = 1e-12);
    }

    #[test]
    fn sliding_is_capped_exactly_and_history_reset() {
        let n = Vec3::new(1.0, 0.0, 0.0);
        let v_t = Vec3::new(0.0, 0.3, -0.4);
        let mut xi = Vec3::new(0.0, 1e-9, 1e-9);
        // Uncapped F_t = −100 (0, 1.3e-9, 6e-10) − 4e-7 (0, 0.3, −0.4) = (0, −2.5e-7, 1e-7) N.
        let cap = coulomb_cap(0.5, 1e-7);
        assert_eq!(cap, 5e-8);
        let f = tangential_force(&mut xi, &n, &v_t, K_T, GAMMA_T, cap, DT);
        let uncapped = -K_T * Vec3::new(0.0, 1.3e-9, 6e-10) - GAMMA_T * v_t;
        // Tolerance 1e-14: exact up to rounding.
        assert_relative_eq!(f.norm(), cap, max_relative = 1e-14);
        assert_relative_eq!(f.normalize(), uncapped.normalize(), max_relative = 1e-14);
        // The reset spring reproduces the capped force and stays in the tangent plane.
        assert_relative_eq!(-K_T * xi - GAMMA_T * v_t, f, max_relative = 1e-12);
        assert!(xi.dot(&n).abs() < 1e-25);
        // Sliding on: the force stays at the cap, the spring does not grow beyond
        // (cap + γ_t |v_t|)/k_t, and the friction turns to oppose the slip.
        let longest = (cap + GAMMA_T * v_t.norm()) / K_T;
        let mut f = f;
        for _ in 0..200 {
            f = tangential_force(&mut xi, &n, &v_t, K_T, GAMMA_T, cap, DT);
            assert_relative_eq!(f.norm(), cap, max_relative = 1e-14);
            assert!(xi.norm() <= longest * (1.0 + 1e-14));
        }
        // Each step adds −k_t v_t dt (here of length = cap) and rescales: the angle to −v_t
        // halves every step, so after 200 steps it is far below the tolerance 1e-12.
        assert_relative_eq!(f.normalize(), -v_t.normalize(), epsilon = 1e-12);
        // A contact in tension has no friction; the spring carries only the damper.
        assert_eq!(coulomb_cap(0.5, -1e-7), 0.0);
        let f0 = tangential_force(&mut xi, &n, &v_t, K_T, GAMMA_T, 0.0, DT);
        assert_eq!(f0, Vec3::zeros());
        assert_relative_eq!(xi, -GAMMA_T * v_t / K_T, max_relative = 1e-12);
    }

    #[test]
    fn history_rotates_into_the_new_tangent_plane() {
        let mut xi = Vec3::new(3e-10, 4e-10, 0.0);
        let old_length = xi.norm();
        // The contact normal tilted by 30° towards x.
        let (s, c) = (30f64.to_radians().sin(), 30f64.to_radians().cos());
        let n = Vec3::new(s, 0.0, c);
        // Zero velocity and a large cap: only the rotation acts.
        let f = tangential_force(&mut xi, &n, &Vec3::zeros(), K_T, GAMMA_T, 1.0, DT);
        // Tolerances: length to 1e-14 (rounding), ⟂ n to 1e-24 m (1e-14 of |ξ|).
        assert_relative_eq!(xi.norm(), old_length, max_relative = 1e-14);
        assert!(xi.dot(&n).abs() < 1e-24, "{}", xi.dot(&n));
        assert_relative_eq!(f, -K_T * xi, max_relative = 1e-14);
        // It is the projection, rescaled: same direction as ξ − (ξ·n) n.
        let old = Vec3::new(3e-10, 4e-10, 0.0);
        let projected = old - old.dot(&n) * n;
        assert_relative_eq!(xi.normalize(), projected.normalize(), max_relative = 1e-14);
        // A history along the new normal has no tangential part left.
        let mut along = 2e-10 * n;
        tangential_force(&mut along, &n, &Vec3::zeros(), K_T, GAMMA_T, 1.0, DT);
        assert_eq!(along, Vec3::zeros());
    }

    #[test]
    fn rolling_without_slip_has_no_tangential_velocity() {
        // Sphere of radius a rolling along +x on a wall below it: n = −z (centre to wall),
        // ω = v/a about +y.
        let (a, v) = (2.1e-6, 1e-3);
        let n = Vec3::new(0.0, 0.0, -1.0);
        let (v_n, v_t) = contact_velocity(
            &Vec3::new(v, 0.0, 0.0),
            &Vec3::zeros(),
            &Vec3::new(0.0, v / a, 0.0),
            &Vec3::zeros(),
            a,
            0.0,
            &n,
        );
        // Tolerance 1e-18 m/s: rounding of v = 1e-3 m/s.
        assert!(v_n.abs() < 1e-18 && v_t.norm() < 1e-18, "{v_n} {v_t}");
        // Two spheres (radii 2 µm and 1 µm) rolling on each other like gears.
        let n = Vec3::new(0.0, 1.0, 0.0);
        let w_i = Vec3::new(0.0, 0.0, 500.0);
        let (v_n, v_t) = contact_velocity(
            &Vec3::new(1e-4, 0.0, 0.0),
            &Vec3::new(1e-4, 0.0, 0.0),
            &w_i,
            &(-2.0 * w_i),
            2e-6,
            1e-6,
            &n,
        );
        assert!(v_n.abs() < 1e-18 && v_t.norm() < 1e-18, "{v_n} {v_t}");
        // Pure sliding: i moves along +x over a wall; spin adds a ω × a n part.
        let (v_n, v_t) = contact_velocity(
            &Vec3::new(v, 0.0, -2e-4),
            &Vec3::zeros(),
            &Vec3::new(0.0, -v / a, 0.0),
            &Vec3::zeros(),
            a,
            0.0,
            &Vec3::new(0.0, 0.0, -1.0),
        );
        assert_relative_eq!(v_n, 2e-4, max_relative = 1e-14);
        assert_relative_eq!(v_t, Vec3::new(2.0 * v, 0.0, 0.0), max_relative = 1e-14);
    }

    #[test]
    fn friction_opposes_sliding_and_torques_follow() {
        // i slides along +x relative to j; the friction on i points along −x and spins i
        // (n = +y, arm a): M_i = a n × F_t = a (0,1,0) × (−F,0,0) = (0, 0, a F).
        let n = Vec3::new(0.0, 1.0, 0.0);
        let (_, v_t) = contact_velocity(
            &Vec3::new(1e-3, 0.0, 0.0),
            &Vec3::zeros(),
            &Vec3::zeros(),
            &Vec3::zeros(),
            1e-6,
            2e-6,
            &n,
        );
        let mut xi = Vec3::zeros();
        let f = tangential_force(&mut xi, &n, &v_t, K_T, GAMMA_T, 1e-12, DT);
        assert!(f.x < 0.0 && f.y == 0.0 && f.z == 0.0, "{f}");
        let (m_i, m_j) = contact_torques(&n, &f, 1e-6, 2e-6);
        assert_relative_eq!(m_i, Vec3::new(0.0, 0.0, 1e-6 * 1e-12), max_relative = 1e-12);
        assert_relative_eq!(m_j, 2.0 * m_i, max_relative = 1e-14);
        // The torques spin both bodies so as to reduce the slip of the contact point.
        let (_, slowed) = contact_velocity(
            &Vec3::new(1e-3, 0.0, 0.0),
            &Vec3::zeros(),
            &(m_i / m_i.norm()),
            &(m_j / m_j.norm()),
            1e-6,
            2e-6,
            &n,
        );
        assert_relative_eq!(
            slowed,
            Vec3::new(1e-3 - 3e-6, 0.0, 0.0),
            max_relative = 1e-12
        );
    }
}
