//! Hertz normal contact with viscoelastic damping (SPEC §1.1) and the effective
//! quantities of a contact pair shared by the tangential (§1.2) and rolling (§1.3) laws.
//!
//! For an overlap δ > 0 and overlap rate δ̇ (positive while approaching):
//! F_n = k_n δ + γ_n δ̇,  k_n = 4/3 Y* √(R* δ),  S_n = 2 Y* √(R* δ),
//! γ_n = −2 √(5/6) β √(S_n m*),  β = ln e / √(ln² e + π²)  (SPEC §1.1, corrected),
//! with 1/Y* = (1−ν1²)/Y1 + (1−ν2²)/Y2, 1/R* = 1/a1 + 1/a2, 1/m* = 1/m1 + 1/m2 and
//! 1/G* = 2(2−ν1)(1+ν1)/Y1 + 2(2−ν2)(1+ν2)/Y2. This is LIGGGHTS' `normal_model_hertz`
//! (which writes the damper as −γ_n v_n with v_n the separation rate); a wall has
//! infinite radius and mass, so that R* = a and m* = m.
//!
//! The total normal force is reported as is, including the short attractive tail the
//! damper produces at the end of a damped contact: whether to clip it (LIGGGHTS'
//! `limitForce`) is the caller's decision, and a clip must act on the contact force only,
//! never on an adhesive (colloid) part added to it — damping or clipping the cohesive
//! part is a known peer bug.

use std::f64::consts::PI;

use super::multi_hertz::{effective_modulus, effective_radius};
use crate::error::{Check, Result};
use crate::materials::Mechanical;

/// √(5/6), the factor of the damping coefficients (SPEC §1.1, §1.2).
const SQRT_FIVE_SIXTHS: f64 = 0.912_870_929_175_276_8;

/// The damping coefficient of a contact, γ = −2 √(5/6) β √(S m*) (N s/m, ≤ 0), for the
/// restitution factor β ([`restitution_beta`]), the contact stiffness S (N/m) and the
/// effective mass m* (kg): SPEC §1.1 with S = S_n = 2Y*√(R*δ), §1.2 with S = S_t =
/// 8G*√(R*δ), §1.4 with the microgel's multi-Hertz stiffness. The one place the law is
/// written: the Hertz law ([`HertzLaw`], which factors √(R*δ) out of S) and the microgel
/// contact ([`super::kernel::Normal::damped`]) call it.
#[inline]
pub fn damping_coefficient(beta: f64, stiffness: f64, m_eff: f64) -> f64 {
    -2.0 * SQRT_FIVE_SIXTHS * beta * (stiffness * m_eff).sqrt()
}

/// Prefactor of the elastic Hertz collision duration, t_c = 2.868 (m*²/(R* Y*² v))^{1/5}
/// (SPEC §1.5; the exact value 2.94·(15/16)^{2/5} = 2.8683).
const COLLISION_TIME_FACTOR: f64 = 2.868;

/// Damping ratio β = ln e / √(ln² e + π²) of a restitution coefficient e in (0, 1]
/// (SPEC §1.1, corrected: the square root); β ≤ 0, and β = 0 for e = 1.
pub fn restitution_beta(e: f64) -> f64 {
    let l = e.ln();
    l / (l * l + PI * PI).sqrt()
}

/// Effective quantities of a contact pair (SPEC §1.1, §1.2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HertzPair {
    /// Effective Young's modulus Y*, Pa.
    pub y_eff: f64,
    /// Effective shear modulus G*, Pa.
    pub g_eff: f64,
    /// Effective radius R*, m.
    pub r_eff: f64,
    /// Effective mass m*, kg.
    pub m_eff: f64,
    /// Damping ratio β of the pair's restitution coefficient (≤ 0).
    pub beta: f64,
    /// Sliding friction coefficient μ of the pair.
    pub friction: f64,
    /// Rolling friction coefficient μ_r of the pair.
    pub rolling_friction: f64,
}

/// The normal contact force and its parts (N, repulsive positive) and coefficients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalForce {
    /// k_n δ + γ_n δ̇, not clipped: negative (attractive) at the end of a damped contact.
    pub total: f64,
    /// Elastic part k_n δ = 4/3 Y* √R* δ^{3/2} (≥ 0).
    pub elastic: f64,
    /// Damping part γ_n δ̇.
    pub damping: f64,
    /// Secant stiffness k_n = 4/3 Y* √(R* δ), N/m (the tangent stiffness is 3/2 k_n).
    pub stiffness: f64,
    /// Damping coefficient γ_n ≥ 0, N s/m.
    pub gamma: f64,
}

/// The Hertz normal law with its viscoelastic damping and the tangential coefficients
/// (SPEC §1.1–§1.2) of one pair, its constants folded. For an overlap δ ≥ 0 let
/// ρ = √(R* δ); then
/// F_n = k_n δ + γ_n δ̇ with k_n δ = (4/3) Y* √R* δ^{3/2}, k_n = (4/3 Y*) ρ,
/// γ_n = −2√(5/6) β √(S_n m*) with S_n = 2 Y* ρ, evaluated as [−2√(5/6) β √(2 Y* m*)] · √ρ,
/// k_t = 8 G* ρ, γ_t = [−2√(5/6) β √(8 G* m*)] · √ρ
/// (the bracketed factors are [`damping_coefficient`] at S = 2Y*, 8G*): two square roots
/// per contact and no division. The one spelling of the law that runs: the engine's contact
/// kernel ([`super::kernel::ContactKernel::hertz`]) and the reference [`HertzPair::normal`]
/// evaluate [`Self::at`], so the two agree bit for bit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HertzLaw {
    /// R*, m.
    r_eff: f64,
    /// 4/3 Y*, Pa.
    normal_stiffness: f64,
    /// −2√(5/6) β √(2 Y* m*), N s/m per m^{1/2}.
    normal_damping: f64,
    /// 8 G*, Pa.
    tangential_stiffness: f64,
    /// −2√(5/6) β √(8 G* m*), N s/m per m^{1/2}.
    tangential_damping: f64,
}

impl HertzLaw {
    /// The law of the pair `hertz`.
    pub fn new(hertz: &HertzPair) -> Self {
        // γ = damping_coefficient(β, S, m*) with S = c √(R*δ) is this factor · (R*δ)^{1/4}
        let factor = |c: f64| damping_coefficient(hertz.beta, c, hertz.m_eff);
        Self {
            r_eff: hertz.r_eff,
            normal_stiffness: 4.0 / 3.0 * hertz.y_eff,
            normal_damping: factor(2.0 * hertz.y_eff),
            tangential_stiffness: 8.0 * hertz.g_eff,
            tangential_damping: factor(8.0 * hertz.g_eff),
        }
    }

    /// The normal force and the tangential coefficients (k_t N/m, γ_t N s/m) at overlap
    /// δ = `overlap` (m, ≥ 0) and overlap rate δ̇ = `rate` (m/s, positive approaching).
    #[inline(always)]
    pub fn at(&self, overlap: f64, rate: f64) -> (NormalForce, (f64, f64)) {
        let root = (self.r_eff * overlap).sqrt();
        let quarter = root.sqrt();
        let stiffness = self.normal_stiffness * root;
        let gamma = self.normal_damping * quarter;
        let elastic = stiffness * overlap;
        let damping = gamma * rate;
        let normal = NormalForce {
            total: elastic + damping,
            elastic,
            damping,
            stiffness,
            gamma,
        };
        let tangential = (
            self.tangential_stiffness * root,
            self.tangential_damping * quarter,
        );
        (normal, tangential)
    }
}

/// Accepts a radius or mass that is either finite and > 0 or +∞ (a wall).
fn positive_or_infinite(name: &str, unit: &'static str, v: f64) -> Result<f64> {
    if v == f64::INFINITY {
        Ok(v)
    } else {
        Check::new(name, unit, v).positive()
    }
}

impl HertzPair {
    /// Pair of body 1 (material `m1`, radius `r1` > 0 m, mass `mass1` > 0 kg) and body 2;
    /// `r2` / `mass2` = `f64::INFINITY` for a wall (the wall's Y and ν still enter Y*, G*).
    ///
    /// Restitution, friction and rolling friction of two different materials are mixed
    /// by the arithmetic mean (LIGGGHTS takes a user matrix per pair of types instead);
    /// β follows from the mixed e.
    pub fn new(
        m1: &Mechanical,
        r1: f64,
        mass1: f64,
        m2: &Mechanical,
        r2: f64,
        mass2: f64,
    ) -> Result<Self> {
        let m1 = m1.validated("contact material 1")?;
        let m2 = m2.validated("contact material 2")?;
        let r1 = Check::new("contact radius 1", "m", r1).positive()?;
        let mass1 = Check::new("contact mass 1", "kg", mass1).positive()?;
        let r2 = positive_or_infinite("contact radius 2", "m", r2)?;
        let mass2 = positive_or_infinite("contact mass 2", "kg", mass2)?;
        let shear_compliance =
            |m: &Mechanical| 2.0 * (2.0 - m.poisson) * (1.0 + m.poisson) / m.young;
        let restitution = 0.5 * (m1.restitution + m2.restitution);
        Ok(Self {
            y_eff: effective_modulus(m1.young, m1.poisson, m2.young, m2.poisson),
            g_eff: 1.0 / (shear_compliance(&m1) + shear_compliance(&m2)),
            r_eff: effective_radius(r1, r2),
            m_eff: 1.0 / (1.0 / mass1 + 1.0 / mass2),
            beta: restitution_beta(restitution),
            friction: 0.5 * (m1.friction + m2.friction),
            rolling_friction: 0.5 * (m1.rolling_friction + m2.rolling_friction),
        })
    }

    /// A sphere (material `particle`, `radius`, `mass`) against a flat wall of material
    /// `wall`: [`HertzPair::new`] with infinite wall radius and mass (R* = a, m* = m).
    pub fn with_wall(
        particle: &Mechanical,
        radius: f64,
        mass: f64,
        wall: &Mechanical,
    ) -> Result<Self> {
        Self::new(particle, radius, mass, wall, f64::INFINITY, f64::INFINITY)
    }

    /// The Hertz law of this pair ([`HertzLaw`]).
    pub fn law(&self) -> HertzLaw {
        HertzLaw::new(self)
    }

    /// Normal force for overlap δ (m) and overlap rate δ̇ (m/s, positive while
    /// approaching): F_n = k_n δ + γ_n δ̇, k_n = 4/3 Y* √(R*δ), S_n = 2Y*√(R*δ),
    /// γ_n = −2√(5/6) β √(S_n m*) (SPEC §1.1, corrected), evaluated by [`HertzLaw::at`].
    /// Zero for δ ≤ 0 (no contact).
    ///
    /// `total` is not clipped at 0 (see the module documentation): the caller decides.
    #[inline]
    pub fn normal(&self, overlap: f64, overlap_rate: f64) -> NormalForce {
        self.normal_and_tangential(overlap, overlap_rate).0
    }

    /// Elastic energy of the normal spring, 8/15 Y* √R* δ^{5/2} (J), with
    /// d/dδ of it = k_n δ; zero for δ ≤ 0.
    pub fn elastic_energy(&self, overlap: f64) -> f64 {
        let delta = overlap.max(0.0);
        8.0 / 15.0 * self.y_eff * self.r_eff.sqrt() * delta * delta * delta.sqrt()
    }

    /// Tangential stiffness and damping (SPEC §1.2) at overlap δ:
    /// k_t = S_t = 8 G* √(R*δ) (N/m), γ_t = −2√(5/6) β √(S_t m*) (N s/m); zero for δ ≤ 0.
    #[inline]
    pub fn tangential_coefficients(&self, overlap: f64) -> (f64, f64) {
        self.normal_and_tangential(overlap, 0.0).1
    }

    /// [`Self::normal`] and [`Self::tangential_coefficients`] together ([`HertzLaw::at`]
    /// at δ = max(`overlap`, 0)).
    #[inline]
    pub fn normal_and_tangential(
        &self,
        overlap: f64,
        overlap_rate: f64,
    ) -> (NormalForce, (f64, f64)) {
        self.law().at(overlap.max(0.0), overlap_rate)
    }

    /// Elastic Hertz collision duration t_c = 2.868 (m*²/(R* Y*² v))^{1/5} (s) of a
    /// head-on impact at relative normal speed `speed` (> 0 m/s; SPEC §1.5).
    pub fn collision_time(&self, speed: f64) -> f64 {
        COLLISION_TIME_FACTOR
            * (self.m_eff * self.m_eff / (self.r_eff * self.y_eff * self.y_eff * speed)).powf(0.2)
    }

    /// Largest overlap of an elastic head-on impact at `speed` (m/s), from ½ m* v² =
    /// 8/15 Y* √R* δ_max^{5/2}: δ_max = (15 m* v² / (16 Y* √R*))^{2/5} (m).
    pub fn max_overlap(&self, speed: f64) -> f64 {
        (15.0 * self.m_eff * speed * speed / (16.0 * self.y_eff * self.r_eff.sqrt())).powf(0.4)
    }

    /// Largest overlap (m) of a head-on impact at `speed` (m/s) deepened by adhesion: a
    /// constant attraction `adhesion` F_a (N, the colloid force held below the closest
    /// approach) pulls through the whole compression, and the pair arrives with the well
    /// energy `well` ΔW (J) on top of ½ m* v²:
    /// 8/15 Y* √R* δ^{5/2} = ½ m* v² + ΔW + F_a δ. The left side minus the right is convex
    /// in δ > 0 and negative at 0, so Newton's method from above decreases monotonically
    /// to its one root. Without adhesion and well it is [`Self::max_overlap`].
    pub fn adhesive_max_overlap(&self, speed: f64, adhesion: f64, well: f64) -> f64 {
        let a = 8.0 / 15.0 * self.y_eff * self.r_eff.sqrt();
        let (f, k) = (
            adhesion.max(0.0),
            0.5 * self.m_eff * speed * speed + well.max(0.0),
        );
        if f == 0.0 {
            return (k / a).powf(0.4);
        }
        // above the root: where a δ^{5/2} exceeds both 2K and 2Fδ
        let mut d = 2.0 * (2.0 * k / a).powf(0.4).max((2.0 * f / a).powf(2.0 / 3.0));
        for _ in 0..100 {
            let g = a * d.powf(2.5) - f * d - k;
            let step = g / (2.5 * a * d.powf(1.5) - f);
            d -= step;
            if step.abs() <= 1e-14 * d {
                break;
            }
        }
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Polystyrene of the studies (SPEC §4): Y = 3.6 GPa, ν = 0.45, ρ = 1000 kg/m³.
    fn polystyrene(restitution: f64) -> Mechanical {
        Mechanical {
            young: 3.6e9,
            poisson: 0.45,
            restitution,
            friction: 0.5,
            rolling_friction: 0.01,
            density: 1000.0,
        }
    }

    fn pdms(restitution: f64) -> Mechanical {
        Mechanical {
            young: 8.7e6,
            density: 965.0,
            ..polystyrene(restitution)
        }
    }

    /// A 4.2 µm-diameter sphere (SPEC: the tables' "4.2 µm" is the diameter).
    const A: f64 = 2.1e-6;

    fn mass(m: &Mechanical) -> f64 {
        4.0 / 3.0 * PI * A.powi(3) * m.density
    }

    fn ps_pair(e: f64) -> HertzPair {
        let ps = polystyrene(e);
        HertzPair::new(&ps, A, mass(&ps), &ps, A, mass(&ps)).unwrap()
    }

    fn ps_wall(e: f64) -> HertzPair {
        let ps = polystyrene(e);
        HertzPair::with_wall(&ps, A, mass(&ps), &pdms(e)).unwrap()
    }

    /// The fused evaluation gives bit-for-bit the separate ones (one [`HertzLaw::at`]).
    #[test]
    fn fused_normal_and_tangential_equal_separate() {
        let pair = HertzPair::new(
            &polystyrene(0.6),
            2.1e-6,
            4e-14,
            &pdms(0.6),
            f64::INFINITY,
            f64::INFINITY,
        )
        .unwrap();
        for (overlap, rate) in [(1e-9, 0.01), (3e-8, -0.2), (0.0, 0.1), (-1e-9, 0.1)] {
            let (n, t) = pair.normal_and_tangential(overlap, rate);
            assert_eq!(n, pair.normal(overlap, rate));
            assert_eq!(t, pair.tangential_coefficients(overlap));
        }
    }

    #[test]
    fn beta_hand_values() {
        // ln 0.6 = −0.510825624; √(0.260942818 + 9.869604404) = 3.182852183;
        // β = −0.160493047. ln 0.95 = −0.051293294; √(0.002630999 + π²) = 3.141911552;
        // β = −0.016324987. Tolerance 1e-8: the 9 digits carried by hand.
        assert_relative_eq!(restitution_beta(0.6), -0.160_493_047, max_relative = 1e-8);
        assert_relative_eq!(restitution_beta(0.95), -0.016_324_987, max_relative = 1e-8);
        assert_eq!(restitution_beta(1.0), 0.0);
    }

    #[test]
    fn polystyrene_pair_hand_values() {
        // m = 4/3 π (2.1e-6)³ · 1000 = 3.8792386e-14 kg, m* = m/2 = 1.9396193e-14 kg,
        // R* = a/2 = 1.05e-6 m, Y* = Y/(2(1−ν²)) = 3.6e9/1.595 = 2.2570533e9 Pa,
        // G* = Y/(4(2−ν)(1+ν)) = 3.6e9/8.99 = 4.0044494e8 Pa.
        let p = ps_pair(0.6);
        assert_relative_eq!(p.m_eff, 1.939_619_3e-14, max_relative = 1e-7);
        assert_relative_eq!(p.r_eff, 1.05e-6, max_relative = 1e-15);
        assert_relative_eq!(p.y_eff, 2.257_053_3e9, max_relative = 1e-7);
        assert_relative_eq!(p.g_eff, 4.004_449_4e8, max_relative = 1e-7);
        // δ = 1 nm: √(R*δ) = 3.2403703e-8 m, k_n = 4/3 Y* √(R*δ) = 97.515847 N/m,
        // S_n = 146.27377 N/m, γ_n = −2·0.91287093·(−0.16049305)·√(S_n m*) = 4.9355672e-7 N s/m;
        // k_t = 8 G* √(R*δ) = 103.80719 N/m, γ_t = 4.1578380e-7 N s/m.
        // Tolerance 1e-7: the 8 digits carried by hand.
        let f = p.normal(1e-9, 1e-3);
        assert_relative_eq!(f.stiffness, 97.515_847, max_relative = 1e-7);
        assert_relative_eq!(f.gamma, 4.935_567_2e-7, max_relative = 1e-7);
        assert_relative_eq!(f.elastic, 97.515_847e-9, max_relative = 1e-7);
        assert_relative_eq!(f.damping, 4.935_567_2e-10, max_relative = 1e-7);
        assert_eq!(f.total, f.elastic + f.damping);
        let (k_t, g_t) = p.tangential_coefficients(1e-9);
        assert_relative_eq!(k_t, 103.807_19, max_relative = 1e-7);
        assert_relative_eq!(g_t, 4.157_838_0e-7, max_relative = 1e-7);
        // t_c = 2.868 (m*²/(R* Y*² v))^{1/5}: 6.7144611e-8 s at 0.01 m/s and
        // 4.2365385e-8 s at 0.1 m/s — also LIGGGHTS' analytic column
        // (peers/liggghts/collision/results_collision.md: 6.7145e-08, 4.2365e-08).
        assert_relative_eq!(p.collision_time(0.01), 6.714_461_1e-8, max_relative = 1e-7);
        assert_relative_eq!(p.collision_time(0.1), 4.236_538_5e-8, max_relative = 1e-7);
        // Elastic max overlap, same file: 2.2815e-10 m and 1.4395e-09 m (5 digits printed).
        assert_relative_eq!(p.max_overlap(0.01), 2.2815e-10, max_relative = 5e-5);
        assert_relative_eq!(p.max_overlap(0.1), 1.4395e-9, max_relative = 5e-5);
        assert_relative_eq!(ps_pair(0.95).beta, -0.016_324_987, max_relative = 1e-8);
    }

    #[test]
    fn polystyrene_on_pdms_wall_hand_values() {
        // Y* = 1/(0.7975/3.6e9 + 0.7975/8.7e6) = 1/(0.7975·1.1522082e-7) = 1.0882791e7 Pa,
        // G* = 1/(4.495·1.1522082e-7) = 1.9308177e6 Pa, R* = a, m* = m = 3.8792386e-14 kg.
        let w = ps_wall(0.95);
        assert_relative_eq!(w.y_eff, 1.088_279_1e7, max_relative = 1e-7);
        assert_relative_eq!(w.g_eff, 1.930_817_7e6, max_relative = 1e-7);
        assert_eq!(w.r_eff, A);
        assert_eq!(w.m_eff, mass(&polystyrene(0.95)));
        // δ = 1 nm: √(aδ) = 4.5825757e-8 m, k_n = 0.66494950 N/m, S_n = 0.99742425 N/m,
        // γ_n = −2·0.91287093·(−0.016324987)·√(S_n m) = 5.8628047e-9 N s/m.
        let f = w.normal(1e-9, 0.0);
        assert_relative_eq!(f.stiffness, 0.664_949_50, max_relative = 1e-7);
        assert_relative_eq!(f.gamma, 5.862_804_7e-9, max_relative = 1e-7);
        assert_eq!(f.damping, 0.0);
        // t_c: 6.5153503e-7 s at 0.01 m/s, 4.1109081e-7 s at 0.1 m/s.
        assert_relative_eq!(w.collision_time(0.01), 6.515_350_3e-7, max_relative = 1e-7);
        assert_relative_eq!(w.collision_time(0.1), 4.110_908_1e-7, max_relative = 1e-7);
    }

    #[test]
    fn normal_force_is_not_clipped_and_zero_out_of_contact() {
        let p = ps_pair(0.6);
        // Separating fast at a small overlap: the damper outweighs the spring.
        let f = p.normal(1e-11, -0.1);
        assert!(f.total < 0.0 && f.elastic > 0.0, "{f:?}");
        assert_eq!(f.total, f.elastic + f.damping);
        let off = p.normal(-1e-9, 0.1);
        assert_eq!((off.total, off.stiffness, off.gamma), (0.0, 0.0, 0.0));
        assert_eq!(p.tangential_coefficients(-1e-9), (0.0, 0.0));
        // Elastic (e = 1): no damping at all.
        assert_eq!(ps_pair(1.0).normal(1e-9, 0.1).damping, 0.0);
        // Energy: dE/dδ = k_n δ (central difference, relative 1e-6 ≫ its 1e-9 error).
        let (d, h) = (1e-9, 1e-13);
        let de = (p.elastic_energy(d + h) - p.elastic_energy(d - h)) / (2.0 * h);
        assert_relative_eq!(de, p.normal(d, 0.0).elastic, max_relative = 1e-6);
    }

    #[test]
    fn mixing_of_different_materials() {
        let (a, b) = (polystyrene(0.6), pdms(0.9));
        let p = HertzPair::new(
            &a,
            A,
            1e-14,
            &Mechanical {
                friction: 0.3,
                rolling_friction: 0.03,
                ..b
            },
            1e-6,
            3e-14,
        )
        .unwrap();
        assert_relative_eq!(p.beta, restitution_beta(0.75), max_relative = 1e-15);
        assert_relative_eq!(p.friction, 0.4, max_relative = 1e-15);
        assert_relative_eq!(p.rolling_friction, 0.02, max_relative = 1e-15);
        assert_relative_eq!(p.r_eff, 2.1e-6 / 3.1, max_relative = 1e-15);
        assert_relative_eq!(p.m_eff, 0.75e-14, max_relative = 1e-15);
        // Symmetric in the order of the bodies.
        let q = HertzPair::new(
            &Mechanical {
                friction: 0.3,
                rolling_friction: 0.03,
                ..b
            },
            1e-6,
            3e-14,
            &a,
            A,
            1e-14,
        )
        .unwrap();
        assert_relative_eq!(p.y_eff, q.y_eff, max_relative = 1e-15);
        assert_relative_eq!(p.g_eff, q.g_eff, max_relative = 1e-15);
        assert_relative_eq!(p.r_eff, q.r_eff, max_relative = 1e-15);
        assert_relative_eq!(p.m_eff, q.m_eff, max_relative = 1e-15);
    }

    #[test]
    fn invalid_inputs_name_the_parameter() {
        let ps = polystyrene(0.6);
        let msg = HertzPair::new(&ps, -1e-6, 1e-14, &ps, A, 1e-14)
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("contact radius 1") && msg.contains("> 0 m"),
            "{msg}"
        );
        let msg = HertzPair::new(&ps, A, 1e-14, &ps, A, f64::NAN)
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("contact mass 2") && msg.contains("> 0 kg"),
            "{msg}"
        );
        let msg = HertzPair::new(&ps, A, f64::INFINITY, &ps, A, 1e-14)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("contact mass 1"), "{msg}");
        let bad = Mechanical {
            restitution: 0.0,
            ..ps
        };
        let msg = HertzPair::with_wall(&ps, A, 1e-14, &bad)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("contact material 2.restitution"), "{msg}");
    }

    /// Outcome of a 1-D head-on collision integrated with velocity Verlet.
    #[derive(Debug)]
    struct Collision {
        /// Separation speed after / approach speed before.
        restitution: f64,
        /// Time between the linearly interpolated zero crossings of the overlap, s.
        duration: f64,
        /// Steps inside the contact with an attractive (negative) total normal force.
        attractive_steps: usize,
        /// Largest |E(t) − E(0)| / E(0) of kinetic + elastic energy over the run.
        energy_error: f64,
    }

    /// Head-on collision along x of body i (mass `m_i`, at x < 0, moving +x) and body j
    /// (mass `m_j`, ∞ = a fixed wall), relative approach speed `v`, surfaces `gap` apart
    /// at t = 0; contact centre distance `reach` (a_i + a_j, or a for a wall).
    ///
    /// The scheme of LIGGGHTS' `fix nve/sphere`: half kick, drift, force from the new
    /// positions and the half-step velocities, half kick. The overlap is recorded after
    /// every step and the duration measured as in peers/liggghts/collision/
    /// analyze_collision.py (linear interpolation of the two zero crossings).
    fn collide(
        pair: &HertzPair,
        m_i: f64,
        m_j: f64,
        reach: f64,
        v: f64,
        gap: f64,
        dt: f64,
    ) -> Collision {
        let wall = m_j.is_infinite();
        // Momentum split so that the centre of mass rests (LIGGGHTS: ±v/2 for equal masses).
        let (mut v_i, mut v_j) = if wall {
            (v, 0.0)
        } else {
            (v * m_j / (m_i + m_j), -v * m_i / (m_i + m_j))
        };
        let (mut x_i, mut x_j) = (-0.5 * (reach + gap), 0.5 * (reach + gap));
        let inv_j = if wall { 0.0 } else { 1.0 / m_j };
        let kinetic =
            |vi: f64, vj: f64| 0.5 * m_i * vi * vi + if wall { 0.0 } else { 0.5 * m_j * vj * vj };
        let e0 = kinetic(v_i, v_j);
        let mut force = 0.0; // on j, +x; on i, −force
        let mut overlaps = vec![(0.0, reach - (x_j - x_i))];
        let (mut attractive_steps, mut energy_error) = (0, 0.0f64);
        // Free flight to contact, the contact (< 2 t_c), and as much free flight after.
        let steps = (2.0 * gap / v / dt + 2.0 * pair.collision_time(v) / dt).ceil() as usize;
        for step in 1..=steps {
            v_i -= 0.5 * dt * force / m_i;
            v_j += 0.5 * dt * force * inv_j;
            x_i += dt * v_i;
            x_j += dt * v_j;
            let overlap = reach - (x_j - x_i);
            force = if overlap > 0.0 {
                pair.normal(overlap, v_i - v_j).total
            } else {
                0.0
            };
            if overlap > 0.0 && force < 0.0 {
                attractive_steps += 1;
            }
            v_i -= 0.5 * dt * force / m_i;
            v_j += 0.5 * dt * force * inv_j;
            overlaps.push((step as f64, overlap));
            let e = kinetic(v_i, v_j) + pair.elastic_energy(overlap);
            energy_error = energy_error.max((e - e0).abs() / e0);
        }
        let inside: Vec<usize> = (0..overlaps.len())
            .filter(|&k| overlaps[k].1 > 0.0)
            .collect();
        let (first, last) = (inside[0], *inside.last().unwrap());
        assert_eq!(last - first + 1, inside.len(), "non-contiguous contact");
        assert!(
            last + 1 < overlaps.len(),
            "the run ended inside the contact"
        );
        let cross = |a: usize, b: usize| {
            let ((sa, oa), (sb, ob)) = (overlaps[a], overlaps[b]);
            sa - oa * (sb - sa) / (ob - oa)
        };
        Collision {
            restitution: (v_j - v_i) / v,
            duration: (cross(last, last + 1) - cross(first - 1, first)) * dt,
            attractive_steps,
            energy_error,
        }
    }

    /// What the sphere hits.
    #[derive(Clone, Copy, Debug)]
    enum Target {
        /// An equal polystyrene sphere.
        Sphere,
        /// A PDMS wall.
        Wall,
    }

    /// The pair of a 4.2 µm PS sphere and `target`.
    fn target_pair(target: Target, e: f64) -> HertzPair {
        match target {
            Target::Sphere => ps_pair(e),
            Target::Wall => ps_wall(e),
        }
    }

    /// Collision of a 4.2 µm PS sphere with `target` at relative speed `v`, step `dt`.
    /// Initial surface gap v · 2e-7 s as in LIGGGHTS' in.collision (2000 steps of 1e-10 s).
    fn collision(target: Target, e: f64, v: f64, dt: f64) -> Collision {
        let m = mass(&polystyrene(e));
        let (m_j, reach) = match target {
            Target::Sphere => (m, 2.0 * A),
            Target::Wall => (f64::INFINITY, A),
        };
        collide(&target_pair(target, e), m, m_j, reach, v, v * 2e-7, dt)
    }

    /// Steps per collision of the step `crate::timestep` recommends for a
    /// collision-limited contact (t_c/50).
    const RECOMMENDED_STEPS_PER_COLLISION: f64 =
        crate::timestep::COLLISION_STEPS / crate::timestep::SAFETY;

    /// Steps per elastic collision time tested: the brief's t_c/200 and the recommended.
    const STEPS_PER_COLLISION: [f64; 2] = [200.0, RECOMMENDED_STEPS_PER_COLLISION];

    #[test]
    fn achieved_restitution_is_the_input() {
        // Tolerance 1 % (brief; SPEC: "within a few %"): the √(5/6) damping form makes e
        // independent of speed; the residual is the discretisation error of the scheme
        // (≲ 0.1 % at t_c/200, ≲ 0.5 % at t_c/50, depending on where in a step the
        // contact begins).
        for target in [Target::Sphere, Target::Wall] {
            for e in [0.6, 0.95] {
                for v in [0.01, 0.1] {
                    let t_c = target_pair(target, e).collision_time(v);
                    for per in STEPS_PER_COLLISION {
                        let c = collision(target, e, v, t_c / per);
                        let err = c.restitution / e - 1.0;
                        println!(
                            "{target:?} e={e} v={v} dt=t_c/{per}: e_achieved={:.6} rel.err={err:.2e}",
                            c.restitution
                        );
                        assert!(err.abs() < 0.01, "{target:?} e={e} v={v} t_c/{per}: {c:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn elastic_collision_lasts_hertz_time_and_conserves_energy() {
        // Duration within 1 % of t_c (t_c's prefactor 2.868 is itself rounded to 1e-4);
        // energy (kinetic + 8/15 Y* √R* δ^{5/2}) within 0.1 % at every step: the O((ω dt)²)
        // oscillation of velocity Verlet, ~4e-5 at t_c/200, ~6e-4 at t_c/50.
        for target in [Target::Sphere, Target::Wall] {
            for v in [0.01, 0.1] {
                let t_c = target_pair(target, 1.0).collision_time(v);
                for per in STEPS_PER_COLLISION {
                    let c = collision(target, 1.0, v, t_c / per);
                    let err = c.duration / t_c - 1.0;
                    println!(
                        "{target:?} e=1 v={v} dt=t_c/{per}: duration/t_c-1={err:.2e} energy={:.2e} 1-e={:.2e}",
                        c.energy_error,
                        1.0 - c.restitution
                    );
                    let case = format!("{target:?} v={v} t_c/{per}: {c:?}");
                    assert!(err.abs() < 0.01, "{case}");
                    assert!(c.energy_error < 1e-3, "{case}");
                    assert!((c.restitution - 1.0).abs() < 1e-3, "{case}");
                    assert_eq!(c.attractive_steps, 0, "{case}");
                }
            }
        }
    }

    #[test]
    fn damped_durations_match_liggghts() {
        // LIGGGHTS-PUBLIC 3.8.0, peers/liggghts/collision/results_collision.md (case
        // in.collision: two 4.2 µm PS spheres, Y = 3.6 GPa, ν = 0.45, ρ = 1000 kg/m³,
        // dt = 1e-10 s, duration by analyze_collision.py):
        // (v_rel, e, achieved e, duration s, steps with attractive normal force).
        const LIGGGHTS: [(f64, f64, f64, f64, usize); 6] = [
            (0.01, 0.6, 0.59995, 7.1425e-8, 103),
            (0.01, 0.95, 0.95001, 6.7501e-8, 15),
            (0.01, 1.0, 1.00000, 6.7151e-8, 0),
            (0.1, 0.6, 0.60000, 4.5057e-8, 65),
            (0.1, 0.95, 0.95004, 4.2589e-8, 9),
            (0.1, 1.0, 1.00000, 4.2369e-8, 0),
        ];
        for (v, e, e_lig, t_lig, attractive) in LIGGGHTS {
            let c = collision(Target::Sphere, e, v, 1e-10);
            let err = c.duration / t_lig - 1.0;
            println!(
                "LIGGGHTS v={v} e={e}: duration rel.err={err:.2e}, e {:.5} vs {e_lig}, attractive steps {} vs {attractive}",
                c.restitution, c.attractive_steps
            );
            // 2 % (brief); the same law and scheme agree far closer.
            assert!(err.abs() < 0.02, "v={v} e={e}: {c:?}");
            // LIGGGHTS prints 5 digits of e: same law, same scheme, so agree to 1e-4.
            assert!((c.restitution - e_lig).abs() < 1e-4, "v={v} e={e}: {c:?}");
            // The unclipped damper: the same attractive tail, on the same 1e-10 s grid
            // (±1 step for rounding differences at the sign change).
            assert!(
                c.attractive_steps.abs_diff(attractive) <= 1,
                "v={v} e={e}: {c:?}"
            );
        }
    }

    /// The adhesive overlap against hand values: without adhesion or well it is the
    /// impact's max_overlap; at rest under a constant attraction F it is the root of
    /// 8/15 Y* √R* δ^{5/2} = F δ, δ = (15 F/(8 Y* √R*))^{2/3} = 2.5^{2/3} × the static
    /// (4/3 Y* √R* δ^{3/2} = F) overlap; a well energy ΔW alone acts as an impact at
    /// √(2ΔW/m*). Tolerance 1e-10: Newton converges to 1e-14 of δ.
    #[test]
    fn adhesive_overlap_hand_values() {
        let h = ps_pair(0.6);
        let v = 0.045;
        assert!((h.adhesive_max_overlap(v, 0.0, 0.0) / h.max_overlap(v) - 1.0).abs() < 1e-12);
        let f = 4e-7;
        let root = (15.0 * f / (8.0 * h.y_eff * h.r_eff.sqrt())).powf(2.0 / 3.0);
        let d = h.adhesive_max_overlap(0.0, f, 0.0);
        assert!((d / root - 1.0).abs() < 1e-10, "{d} {root}");
        let fixed = (3.0 * f / (4.0 * h.y_eff * h.r_eff.sqrt())).powf(2.0 / 3.0);
        assert!((d / fixed - 2.5f64.powf(2.0 / 3.0)).abs() < 1e-9);
        let w = 2e-16;
        let u = (2.0 * w / h.m_eff).sqrt();
        let d = h.adhesive_max_overlap(0.0, 0.0, w);
        assert!((d / h.max_overlap(u) - 1.0).abs() < 1e-10);
        // both together overlap deeper than either
        let both = h.adhesive_max_overlap(v, f, w);
        assert!(
            both > h.adhesive_max_overlap(v, f, 0.0) && both > h.adhesive_max_overlap(v, 0.0, w)
        );
    }
}
