//! The contact force of one pair kind evaluated in one pass (SPEC §1.1–§1.3): Hertz normal
//! force with damping, tangential spring with history and Coulomb cap, rolling friction,
//! with every constant of the pair kind computed once.
//!
//! For an overlap δ > 0 let ρ = √(R* δ). Then (SPEC §1.1, §1.2, §1.3)
//! k_n = (4/3 Y*) ρ,  γ_n = −2√(5/6) β √(2 Y* m*) · √ρ,
//! k_t = 8 G* ρ,      γ_t = −2√(5/6) β √(8 G* m*) · √ρ,
//! ω_reg = μ_r R* / (½ I*) · k_n δ · dt,
//! so both damping coefficients share the one square root √ρ: two roots per contact for
//! the four coefficients instead of three, and no division. The normal law is
//! [`HertzLaw`], the one spelling shared with [`HertzPair::normal`] (bit for bit); the
//! others are [`super::tangential::tangential_force`] and
//! [`super::rolling::rolling_torque`] (with [`super::rolling::default_regularisation`]'s
//! constants folded: they agree to rounding, tested below). A microgel's normal part,
//! whose stiffness is not of the form c ρ, is [`Normal::damped`].

use super::hertz::{HertzLaw, HertzPair, damping_coefficient};
use super::rolling::rolling_torque;
use super::tangential::tangential_force;
use crate::Vec3;

/// Fraction of ω_rel the linear range of the rolling law removes per step (as
/// [`super::rolling::default_regularisation`]: ½).
const ROLLING_DAMPING_PER_STEP: f64 = 0.5;

/// The normal part of a contact: what the tangential and rolling laws need of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Normal {
    /// Total normal force F_n = k_n δ + γ_n δ̇ (N, repulsive positive).
    pub total: f64,
    /// Elastic part k_n δ (N).
    pub elastic: f64,
    /// Tangential stiffness k_t (N/m).
    pub k_t: f64,
    /// Tangential damping coefficient γ_t (N s/m, ≥ 0).
    pub gamma_t: f64,
}

impl Normal {
    /// The normal part of a contact of elastic force F = `elastic` (N) and stiffness
    /// S = dF/dδ = `stiffness` (N/m) of any law (a microgel's multi-Hertz, SPEC §1.4) with
    /// Hertz-type damping, for the pair `hertz` at overlap rate δ̇ = `rate` (m/s):
    /// γ_n = −2√(5/6) β √(S m*) ([`damping_coefficient`]), k_t = S · 4G*/Y* and
    /// γ_t = −2√(5/6) β √(k_t m*). For one Hertz term S = 2Y*√(R*δ), and these are the
    /// S_n and S_t = 8G*√(R*δ) of SPEC §1.1–1.2 ([`HertzLaw`], to rounding: it folds the
    /// constants).
    #[inline(always)]
    pub fn damped(hertz: &HertzPair, elastic: f64, stiffness: f64, rate: f64) -> Self {
        let gamma = damping_coefficient(hertz.beta, stiffness, hertz.m_eff);
        let k_t = stiffness * 4.0 * hertz.g_eff / hertz.y_eff;
        let gamma_t = damping_coefficient(hertz.beta, k_t, hertz.m_eff);
        Self {
            total: elastic + gamma * rate,
            elastic,
            k_t,
            gamma_t,
        }
    }
}

/// What a contact does to body a (−force on b; the rolling torque −m_r on b).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactForces {
    /// Total contact force on a, −F_n n + F_t (N).
    pub force: Vec3,
    /// Tangential force F_t on a (N), acting at the contact point.
    pub tangential: Vec3,
    /// Rolling-friction torque on a (N m).
    pub rolling: Vec3,
}

/// The precomputed constants of a pair kind (one per species pair or species–wall pair).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactKernel {
    /// The normal law and the tangential coefficients.
    hertz: HertzLaw,
    /// Coulomb friction coefficient μ.
    friction: f64,
    /// μ_r R*, m.
    rolling_arm: f64,
    /// μ_r R* / (½ I*), 1/(kg m): ω_reg = this · k_n δ · dt.
    rolling_regularisation: f64,
}

impl ContactKernel {
    /// The constants of the pair `hertz` whose bodies have the effective moment of inertia
    /// I* = I_a I_b/(I_a + I_b) (`inertia_eff`, kg m²; I_a for a wall).
    pub fn new(hertz: &HertzPair, inertia_eff: f64) -> Self {
        Self {
            hertz: HertzLaw::new(hertz),
            friction: hertz.friction,
            rolling_arm: hertz.rolling_friction * hertz.r_eff,
            rolling_regularisation: hertz.rolling_friction * hertz.r_eff
                / (ROLLING_DAMPING_PER_STEP * inertia_eff),
        }
    }

    /// Hertz normal force and tangential coefficients at overlap δ = `overlap` (m, > 0)
    /// and overlap rate δ̇ = `rate` (m/s, positive approaching): [`HertzLaw::at`].
    #[inline(always)]
    pub fn hertz(&self, overlap: f64, rate: f64) -> Normal {
        let (normal, (k_t, gamma_t)) = self.hertz.at(overlap, rate);
        Normal {
            total: normal.total,
            elastic: normal.elastic,
            k_t,
            gamma_t,
        }
    }

    /// Tangential force (spring `xi` advanced over `dt`, SPEC §1.2) and rolling torque
    /// (SPEC §1.3) of a contact with normal part `normal`, unit normal `n` from a to b,
    /// tangential contact-point velocity `v_t` and relative angular velocity
    /// `w_rel` = ω_a − ω_b.
    #[inline(always)]
    pub fn friction(
        &self,
        normal: &Normal,
        n: &Vec3,
        v_t: &Vec3,
        w_rel: &Vec3,
        xi: &mut Vec3,
        dt: f64,
    ) -> ContactForces {
        let cap = self.friction * normal.total.max(0.0);
        let f_t = tangential_force(xi, n, v_t, normal.k_t, normal.gamma_t, cap, dt);
        let elastic = normal.elastic.max(0.0);
        let w_reg = self.rolling_regularisation * elastic * dt;
        let m_r = rolling_torque(w_rel, n, 1.0, elastic, self.rolling_arm, w_reg);
        ContactForces {
            force: -normal.total * n + f_t,
            tangential: f_t,
            rolling: m_r,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::rolling::default_regularisation;
    use crate::materials::Mechanical;
    use approx::assert_relative_eq;

    fn material(restitution: f64, friction: f64, rolling_friction: f64) -> Mechanical {
        Mechanical {
            young: 3.6e9,
            poisson: 0.45,
            restitution,
            friction,
            rolling_friction,
            density: 1000.0,
        }
    }

    /// The laws one by one, as [`ContactKernel`] replaces them.
    fn reference(
        h: &HertzPair,
        inertia: f64,
        (overlap, rate): (f64, f64),
        (n, v_t, w_rel): (&Vec3, &Vec3, &Vec3),
        xi: &mut Vec3,
        dt: f64,
    ) -> ContactForces {
        let normal = h.normal(overlap, rate);
        let (k_t, gamma_t) = h.tangential_coefficients(overlap);
        let cap = h.friction * normal.total.max(0.0);
        let f_t = tangential_force(xi, n, v_t, k_t, gamma_t, cap, dt);
        let w_reg =
            default_regularisation(h.rolling_friction, normal.elastic, h.r_eff, inertia, dt);
        let m_r = rolling_torque(w_rel, n, h.rolling_friction, normal.elastic, h.r_eff, w_reg);
        ContactForces {
            force: -normal.total * n + f_t,
            tangential: f_t,
            rolling: m_r,
        }
    }

    #[test]
    fn fused_kernel_equals_the_separate_laws() {
        let (a, m) = (2.1e-6, 3.9e-14);
        let inertia = 0.4 * m * a * a;
        let dt = 1e-9;
        for (mat, wall) in [
            (material(0.6, 0.5, 0.01), false),
            (material(0.95, 0.3, 0.1), true),
            (material(1.0, 0.5, 0.0), false),
        ] {
            let h = if wall {
                HertzPair::with_wall(&mat, a, m, &mat).unwrap()
            } else {
                HertzPair::new(&mat, a, m, &mat, a, m).unwrap()
            };
            let i_eff = if wall { inertia } else { 0.5 * inertia };
            let kernel = ContactKernel::new(&h, i_eff);
            let n = Vec3::new(0.36, -0.48, 0.8);
            // sticking, sliding (large v_t), slow rolling (below ω_reg), fast rolling,
            // a spring to re-project, and a receding contact in tension
            let cases = [
                (
                    1e-9,
                    1e-3,
                    Vec3::new(1e-4, 0.0, -0.45e-4),
                    Vec3::new(1.0, 2.0, 0.0),
                    Vec3::zeros(),
                ),
                (
                    3e-8,
                    -0.2,
                    Vec3::new(0.8, 0.6, 0.0),
                    Vec3::new(0.0, 1e-9, 0.0),
                    Vec3::new(1e-10, 0.0, 0.0),
                ),
                (
                    1e-9,
                    0.0,
                    Vec3::zeros(),
                    Vec3::new(1e-12, -2e-12, 0.5e-12),
                    Vec3::new(0.0, 3e-11, 1e-11),
                ),
                (
                    2e-9,
                    0.05,
                    Vec3::new(-0.48, -0.36, 0.0),
                    Vec3::new(3e4, 0.0, 1e4),
                    Vec3::new(2e-11, 2e-11, 2e-11),
                ),
                (
                    1e-11,
                    -0.5,
                    Vec3::new(0.48, 0.36, 0.0),
                    Vec3::new(0.0, 0.0, 1e3),
                    Vec3::zeros(),
                ),
            ];
            for (overlap, rate, v_t, w_rel, xi0) in cases {
                let mut xi_ref = xi0;
                let want = reference(
                    &h,
                    i_eff,
                    (overlap, rate),
                    (&n, &v_t, &w_rel),
                    &mut xi_ref,
                    dt,
                );
                let mut xi = xi0;
                let normal = kernel.hertz(overlap, rate);
                let got = kernel.friction(&normal, &n, &v_t, &w_rel, &mut xi, dt);
                // Tolerance 1e-13 relative to each vector's magnitude: the two differ only
                // in the order of a few roundings (μ_r R* and 1/(½ I*) folded into
                // constants); the normal law is the same code.
                let close = |a: Vec3, b: Vec3| (a - b).norm() <= 1e-13 * b.norm().max(1e-300);
                assert!(
                    close(got.force, want.force),
                    "{:?} vs {:?}",
                    got.force,
                    want.force
                );
                assert!(
                    close(got.tangential, want.tangential),
                    "{got:?} vs {want:?}"
                );
                assert!(close(got.rolling, want.rolling), "{got:?} vs {want:?}");
                assert!(close(xi, xi_ref), "{xi} vs {xi_ref}");
                let hn = h.normal(overlap, rate);
                assert_eq!((normal.total, normal.elastic), (hn.total, hn.elastic));
                assert_eq!(
                    (normal.k_t, normal.gamma_t),
                    h.tangential_coefficients(overlap)
                );
            }
        }
    }

    #[test]
    fn hand_values_of_a_polystyrene_pair() {
        // As hertz.rs's hand-checked pair: δ = 1 nm, δ̇ = 1 mm/s, a = 2.1 µm, e = 0.6.
        let mat = material(0.6, 0.5, 0.01);
        let m = 4.0 / 3.0 * std::f64::consts::PI * 2.1e-6f64.powi(3) * 1000.0;
        let h = HertzPair::new(&mat, 2.1e-6, m, &mat, 2.1e-6, m).unwrap();
        let n = ContactKernel::new(&h, 1.0).hertz(1e-9, 1e-3);
        // k_n δ = 97.515847e-9 N, γ_n δ̇ = 4.9355672e-10 N, k_t = 103.80719 N/m,
        // γ_t = 4.1578380e-7 N s/m (tolerance 1e-7: the digits of the hand values).
        assert_relative_eq!(n.elastic, 97.515_847e-9, max_relative = 1e-7);
        assert_relative_eq!(
            n.total,
            97.515_847e-9 + 4.935_567_2e-10,
            max_relative = 1e-7
        );
        assert_relative_eq!(n.k_t, 103.807_19, max_relative = 1e-7);
        assert_relative_eq!(n.gamma_t, 4.157_838_0e-7, max_relative = 1e-7);
    }
}
