//! Time-step bounds of the DEM integrator (SPEC §1.5) and the report that
//! `suggest_timestep()` gives for a configured system.
//!
//! - Rayleigh time t_R = π a √(ρ/G) / (0.1631 ν + 0.8766), G = Y/(2(1+ν)): the transit
//!   time of a Rayleigh surface wave across a particle, the usual DEM reference.
//! - Hertz collision: t_c = 2.868 (m*²/(R* Y*² v))^{1/5}
//!   ([`crate::contact::hertz::HertzPair::collision_time`]); a collision must span at least
//!   [`COLLISION_STEPS`] steps. The contact bound is min(t_R, t_c/[`COLLISION_STEPS`]).
//! - Explicit lubrication: a damper c integrated explicitly changes the relative velocity
//!   by −(c/m*) v dt per step and reverses it unless Δt < m*/c.
//! - Colloid forces: velocity Verlet is stable for a spring of stiffness k only when
//!   ω Δt < 2, ω = √(k/m*), i.e. Δt < 2√(m*/k); k is the largest |dF/dD| of the colloid
//!   table (a softening |dF/dD| > 0, attraction growing towards contact, has the same
//!   time scale).
//!
//! - Adhesive contact: an attraction held below the closest approach pulls the pair
//!   deeper into contact than the impact alone, and a pair falling into a well arrives
//!   faster; the Hertz stiffness grows as δ^{1/2}, so the contact bound is
//!   (t_c/N)(δ_max/δ_a)^{1/4} with δ_a the adhesive overlap
//!   ([`crate::contact::hertz::HertzPair::adhesive_max_overlap`]). Without it the
//!   pack of adhering 4.2 µm spheres of 3.6e6 Pa (xDLVO at D0 = 0.158 nm, issue 22) kept
//!   0.54× the kinetic energy of a step ten times smaller at 0.9 × the Hertz bound.
//!
//! `stable` is the smallest of these (lubrication left out when it is integrated
//! implicitly); `suggested` is [`SAFETY`] × `stable`.

use serde::Serialize;

use crate::error::{Check, Result};

/// Smallest number of steps per Hertz collision of the contact bound t_c/N. Velocity
/// Verlet is stable up to about t_c/2 (the tangent stiffness 2Y*√(R*δ_max) gives
/// ω_max t_c ≈ 4.0); 10 steps (ω_max Δt ≈ 0.4) also keep the tangential spring, whose
/// frequency is ≈ 1.6 × the normal one for spheres of ν = 0.45 (k_t/(2Y*√(R*δ)) =
/// 2(1−ν)/(2−ν), effective mass 2/7 m* with rotation), well inside the limit.
pub const COLLISION_STEPS: f64 = 10.0;

/// Fraction of the stable bound that is suggested, 0.2: for t_R the middle of the usual
/// 10–30 % rule (SPEC §1.5); for a collision-limited contact t_c/50, at which the
/// achieved restitution is within 0.5 % of e, the elastic contact duration within 0.02 %
/// of t_c and the energy within 0.07 % (contact::hertz tests); for a spring ω Δt = 0.4,
/// ≈ 16 steps per period, with the energy of velocity Verlet fluctuating by
/// ≈ (ω Δt)²/8 = 2 % (take 0.1 for 0.5 %).
pub const SAFETY: f64 = 0.2;

/// Rayleigh time t_R = π a √(ρ/G) / (0.1631 ν + 0.8766), G = Y/(2(1+ν)) (s), of a sphere
/// of `radius` a (m), `density` ρ (kg/m³), Young's modulus `young` Y (Pa) and Poisson ratio
/// `poisson` ν (SPEC §1.5).
pub fn rayleigh_time(radius: f64, density: f64, young: f64, poisson: f64) -> f64 {
    let shear = young / (2.0 * (1.0 + poisson));
    std::f64::consts::PI * radius * (density / shear).sqrt() / (0.1631 * poisson + 0.8766)
}

/// Largest step m*/c (s) at which an explicitly integrated damper of `coefficient` c
/// (N s/m) between bodies of effective mass `m_eff` m* (kg) does not reverse the relative
/// velocity in one step (SPEC §1.5). For lubrication c = 6π η R*²/D_lub,min.
pub fn explicit_lubrication_bound(m_eff: f64, coefficient: f64) -> f64 {
    m_eff / coefficient
}

/// Velocity-Verlet stability limit 2/ω = 2√(m*/k) (s) of a spring of `stiffness` k (N/m)
/// between bodies of effective mass `m_eff` m* (kg). This is the limit, not a working
/// step: the recommended step is [`SAFETY`] × it (ω Δt = 0.4).
pub fn stiffness_bound(m_eff: f64, stiffness: f64) -> f64 {
    2.0 * (m_eff / stiffness).sqrt()
}

/// Contact bound min(t_R, t_c/[`COLLISION_STEPS`]) (s) from the Rayleigh time and the
/// Hertz collision duration.
pub fn contact_bound(rayleigh: f64, hertz_collision: f64) -> f64 {
    rayleigh.min(hertz_collision / COLLISION_STEPS)
}

/// Contact bound (s) of an adhesive contact of `hertz` at impact `speed` (m/s) with the
/// attraction `adhesion` (N) held in contact and the well energy `well` (J) gained on the
/// way in: the Hertz bound t_c/[`COLLISION_STEPS`] scaled by (δ_max/δ_a)^{1/4}, the
/// ratio of the stiffest Hertz frequencies of the plain and the adhesive impact.
pub fn adhesive_contact_bound(
    hertz: &crate::contact::hertz::HertzPair,
    speed: f64,
    adhesion: f64,
    well: f64,
) -> f64 {
    let plain = hertz.max_overlap(speed);
    let deep = hertz.adhesive_max_overlap(speed, adhesion, well);
    hertz.collision_time(speed) / COLLISION_STEPS * (plain / deep).powf(0.25)
}

/// A damper of the system: the largest lubrication coefficient and its pair's m*.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Damper {
    /// Effective mass m* of the pair, kg.
    pub m_eff: f64,
    /// Damping coefficient c, N s/m (for lubrication 6π η R*²/D_lub,min).
    pub coefficient: f64,
}

/// A spring of the system: the largest |dF/dD| of a colloid table and its pair's m*.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spring {
    /// Effective mass m* of the pair, kg.
    pub m_eff: f64,
    /// Stiffness |dF/dD|, N/m.
    pub stiffness: f64,
}

/// Which bound sets the stable step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Limit {
    /// The Rayleigh time.
    Rayleigh,
    /// The Hertz collision duration divided by [`COLLISION_STEPS`].
    HertzCollision,
    /// The explicit lubrication damper.
    ExplicitLubrication,
    /// The stiffest colloid force.
    ColloidStiffness,
    /// The Hertz contact deepened by adhesion.
    AdhesiveContact,
}

/// All time-step bounds of a configured system (SPEC §1.5), s.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TimestepReport {
    /// Rayleigh time t_R.
    pub rayleigh: f64,
    /// Elastic Hertz collision duration t_c at the design impact speed.
    pub hertz_collision: f64,
    /// m*/c of the lubrication damper, reported even when it is integrated implicitly.
    pub explicit_lubrication: Option<f64>,
    /// 2√(m*/k) of the stiffest colloid force.
    pub colloid_stiffness: Option<f64>,
    /// The contact bound deepened by adhesion ([`adhesive_contact_bound`]), where a
    /// colloid force attracts in contact or has a well.
    pub adhesive_contact: Option<f64>,
    /// Whether lubrication is integrated implicitly (then it does not bound the step).
    pub lubrication_implicit: bool,
    /// The bound the integrator must respect: min(t_R, t_c/N, colloid, lubrication if
    /// explicit).
    pub stable: f64,
    /// Which bound `stable` is.
    pub limited_by: Limit,
    /// The recommended step, [`SAFETY`] × `stable`.
    pub suggested: f64,
}

impl TimestepReport {
    /// Report from the pieces: `rayleigh` t_R (> 0 s) of the smallest/softest particle
    /// ([`rayleigh_time`]), `hertz_collision` t_c (> 0 s) at the largest expected impact
    /// speed, the stiffest `lubrication` damper and whether it is integrated implicitly,
    /// and the stiffest `colloid` spring. A damper or spring of coefficient 0 sets no bound
    /// (reported as `None`).
    pub fn new(
        rayleigh: f64,
        hertz_collision: f64,
        lubrication: Option<Damper>,
        lubrication_implicit: bool,
        colloid: Option<Spring>,
    ) -> Result<Self> {
        let rayleigh = Check::new("Rayleigh time", "s", rayleigh).positive()?;
        let hertz_collision =
            Check::new("Hertz collision time", "s", hertz_collision).positive()?;
        let explicit_lubrication = match lubrication {
            Some(d) => {
                let m = Check::new("lubrication effective mass", "kg", d.m_eff).positive()?;
                let c =
                    Check::new("lubrication coefficient", "N s/m", d.coefficient).non_negative()?;
                (c > 0.0).then(|| explicit_lubrication_bound(m, c))
            }
            None => None,
        };
        let colloid_stiffness = match colloid {
            Some(s) => {
                let m = Check::new("colloid effective mass", "kg", s.m_eff).positive()?;
                let k = Check::new("colloid stiffness", "N/m", s.stiffness).non_negative()?;
                (k > 0.0).then(|| stiffness_bound(m, k))
            }
            None => None,
        };
        let mut bounds = vec![
            (rayleigh, Limit::Rayleigh),
            (hertz_collision / COLLISION_STEPS, Limit::HertzCollision),
        ];
        if let Some(t) = colloid_stiffness {
            bounds.push((t, Limit::ColloidStiffness));
        }
        if let Some(t) = explicit_lubrication.filter(|_| !lubrication_implicit) {
            bounds.push((t, Limit::ExplicitLubrication));
        }
        let (stable, limited_by) =
            bounds
                .into_iter()
                .fold((f64::INFINITY, Limit::Rayleigh), |best, b| {
                    if b.0 < best.0 { b } else { best }
                });
        Ok(Self {
            rayleigh,
            hertz_collision,
            explicit_lubrication,
            colloid_stiffness,
            adhesive_contact: None,
            lubrication_implicit,
            stable,
            limited_by,
            suggested: SAFETY * stable,
        })
    }

    /// The report with the adhesive contact bound `bound` (s) added, when given.
    pub fn with_adhesive_contact(mut self, bound: Option<f64>) -> Result<Self> {
        if let Some(t) = bound {
            let t = Check::new("adhesive contact bound", "s", t).positive()?;
            self.adhesive_contact = Some(t);
            if t < self.stable {
                self.stable = t;
                self.limited_by = Limit::AdhesiveContact;
                self.suggested = SAFETY * t;
            }
        }
        Ok(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// 4.2 µm polystyrene: a = 2.1 µm, ρ = 1000 kg/m³, Y = 3.6 GPa, ν = 0.45.
    const PS: (f64, f64, f64, f64) = (2.1e-6, 1000.0, 3.6e9, 0.45);

    fn ps_rayleigh() -> f64 {
        rayleigh_time(PS.0, PS.1, PS.2, PS.3)
    }

    #[test]
    fn rayleigh_hand_value() {
        // G = 3.6e9/2.9 = 1.2413793e9 Pa, √(ρ/G) = √(8.0555556e-7) = 8.9752747e-4 s/m,
        // π a = 6.5973446e-6 m, 0.1631·0.45 + 0.8766 = 0.9499950:
        // t_R = 6.5973446e-6 · 8.9752747e-4 / 0.9499950 = 6.2329780e-9 s.
        // Tolerance 1e-7: 8 digits carried by hand.
        assert_relative_eq!(ps_rayleigh(), 6.232_978_0e-9, max_relative = 1e-7);
        // Reduced modulus 3.6 MPa (the studies' larger-step variant): t_R ∝ 1/√Y, ×√1000.
        assert_relative_eq!(
            rayleigh_time(PS.0, PS.1, 3.6e6, PS.3),
            6.232_978_0e-9 * 1000f64.sqrt(),
            max_relative = 1e-7
        );
    }

    #[test]
    fn bounds_are_monotonic() {
        let (a, rho, y, nu) = PS;
        assert!(rayleigh_time(2.0 * a, rho, y, nu) > ps_rayleigh()); // ∝ a
        assert!(rayleigh_time(a, 2.0 * rho, y, nu) > ps_rayleigh()); // ∝ √ρ
        assert!(rayleigh_time(a, rho, 2.0 * y, nu) < ps_rayleigh()); // ∝ 1/√Y
        assert_relative_eq!(
            rayleigh_time(2.0 * a, rho, y, nu),
            2.0 * ps_rayleigh(),
            max_relative = 1e-14
        );
        // Damper: m*/c; heavier pairs tolerate more, stronger dampers less.
        assert_relative_eq!(
            explicit_lubrication_bound(2e-14, 4e-5),
            5e-10,
            max_relative = 1e-14
        );
        assert!(explicit_lubrication_bound(2e-14, 8e-5) < explicit_lubrication_bound(2e-14, 4e-5));
        assert!(explicit_lubrication_bound(4e-14, 4e-5) > explicit_lubrication_bound(2e-14, 4e-5));
        // Spring: 2√(m*/k) = 2√(1e-14/100) = 2e-8 s; four times stiffer halves it.
        assert_relative_eq!(stiffness_bound(1e-14, 100.0), 2e-8, max_relative = 1e-14);
        assert_relative_eq!(stiffness_bound(1e-14, 400.0), 1e-8, max_relative = 1e-14);
        assert!(stiffness_bound(2e-14, 100.0) > stiffness_bound(1e-14, 100.0));
        assert_eq!(contact_bound(1e-9, 5e-8), 1e-9);
        assert_eq!(contact_bound(1e-8, 5e-8), 5e-9);
    }

    #[test]
    fn report_takes_the_smallest_relevant_bound() {
        let t_r = ps_rayleigh();
        // PS pair: t_c = 4.2365e-8 s at 0.1 m/s (t_c/10 < t_R), 6.7145e-8 s at 0.01 m/s.
        let fast = TimestepReport::new(t_r, 4.2365e-8, None, true, None).unwrap();
        assert_eq!(fast.limited_by, Limit::HertzCollision);
        assert_relative_eq!(fast.stable, 4.2365e-9, max_relative = 1e-14);
        assert_relative_eq!(fast.suggested, 0.2 * 4.2365e-9, max_relative = 1e-14);
        let slow = TimestepReport::new(t_r, 6.7145e-8, None, true, None).unwrap();
        assert_eq!((slow.limited_by, slow.stable), (Limit::Rayleigh, t_r));
        // Sphere–wall lubrication at D_lub,min = 1 nm, η = 1 mPa s: c = 6π η a²/D =
        // 8.3127e-5 N s/m, m = 3.8792e-14 kg: m/c = 4.6666e-10 s < t_R.
        let damper = Damper {
            m_eff: 3.8792e-14,
            coefficient: 8.3127e-5,
        };
        let implicit = TimestepReport::new(t_r, 6.7145e-8, Some(damper), true, None).unwrap();
        assert_eq!(implicit.stable, t_r);
        assert_relative_eq!(
            implicit.explicit_lubrication.unwrap(),
            4.6666e-10,
            max_relative = 1e-4
        );
        let explicit = TimestepReport::new(t_r, 6.7145e-8, Some(damper), false, None).unwrap();
        assert_eq!(explicit.limited_by, Limit::ExplicitLubrication);
        assert_eq!(Some(explicit.stable), explicit.explicit_lubrication);
        // PS–PS van der Waals at D_min = 0.158 nm: |dF/dD| = A a/(6 D³) ≈ 1.2e3 N/m,
        // m* = 1.94e-14 kg: 2√(m*/k) ≈ 8e-9 s > t_R; a 100× stiffer law limits the step.
        let vdw = Spring {
            m_eff: 1.94e-14,
            stiffness: 1.24e3,
        };
        let soft = TimestepReport::new(t_r, 6.7145e-8, None, true, Some(vdw)).unwrap();
        assert_eq!(soft.limited_by, Limit::Rayleigh);
        let stiff = Spring {
            stiffness: 1.24e5,
            ..vdw
        };
        let stiff = TimestepReport::new(t_r, 6.7145e-8, None, true, Some(stiff)).unwrap();
        assert_eq!(stiff.limited_by, Limit::ColloidStiffness);
        assert_relative_eq!(
            stiff.stable,
            stiffness_bound(1.94e-14, 1.24e5),
            max_relative = 1e-14
        );
        // A zero coefficient sets no bound.
        let none = TimestepReport::new(
            t_r,
            6.7145e-8,
            Some(Damper {
                coefficient: 0.0,
                ..damper
            }),
            false,
            None,
        );
        assert_eq!(none.unwrap().explicit_lubrication, None);
        let json = serde_json::to_string(&stiff).unwrap();
        assert!(
            json.contains("\"limited_by\":\"colloid_stiffness\""),
            "{json}"
        );
    }

    #[test]
    fn invalid_inputs_name_the_parameter() {
        let msg = TimestepReport::new(0.0, 1e-8, None, true, None)
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("Rayleigh time") && msg.contains("> 0 s"),
            "{msg}"
        );
        let msg = TimestepReport::new(1e-9, f64::NAN, None, true, None)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("Hertz collision time"), "{msg}");
        let bad = Damper {
            m_eff: 1e-14,
            coefficient: -1.0,
        };
        let msg = TimestepReport::new(1e-9, 1e-8, Some(bad), true, None)
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("lubrication coefficient") && msg.contains(">= 0 N s/m"),
            "{msg}"
        );
        let bad = Spring {
            m_eff: 0.0,
            stiffness: 1.0,
        };
        let msg = TimestepReport::new(1e-9, 1e-8, None, true, Some(bad))
            .unwrap_err()
            .to_string();
        assert!(msg.contains("colloid effective mass"), "{msg}");
    }

    /// The adhesive contact bound is the Hertz bound t_c/10 without adhesion, and a
    /// fraction (δ_max/δ_a)^{1/4} of it with: for 4.2 µm polystyrene of 3.6e6 Pa under
    /// the 4e-7 N xDLVO attraction at D0 = 0.158 nm and its 1.9e-16 J well it falls below
    /// half of t_c/10 (the overlap ratio from the closed forms of `HertzPair`, tested
    /// there), and a report with it is limited by it.
    #[test]
    fn adhesive_contact_bound_scales_the_hertz_bound() {
        use crate::contact::hertz::HertzPair;
        use crate::materials::Mechanical;
        let ps = Mechanical {
            young: 3.6e6,
            poisson: 0.45,
            density: 1000.0,
            restitution: 0.6,
            friction: 0.5,
            rolling_friction: 0.01,
        };
        let a = 2.1e-6;
        let m = 4.0 / 3.0 * std::f64::consts::PI * a * a * a * 1000.0;
        let h = HertzPair::new(&ps, a, m, &ps, a, m).unwrap();
        let v = 0.045;
        let plain = h.collision_time(v) / COLLISION_STEPS;
        assert_relative_eq!(
            adhesive_contact_bound(&h, v, 0.0, 0.0),
            plain,
            max_relative = 1e-12
        );
        let deep = adhesive_contact_bound(&h, v, 4e-7, 1.9e-16);
        let ratio = (h.max_overlap(v) / h.adhesive_max_overlap(v, 4e-7, 1.9e-16)).powf(0.25);
        assert_relative_eq!(deep / plain, ratio, max_relative = 1e-12);
        assert!(deep < 0.5 * plain, "{deep} against {plain}");
        let r = TimestepReport::new(ps_rayleigh() * 1e3, h.collision_time(v), None, true, None)
            .unwrap()
            .with_adhesive_contact(Some(deep))
            .unwrap();
        assert_eq!((r.stable, r.limited_by), (deep, Limit::AdhesiveContact));
        assert_relative_eq!(r.suggested, SAFETY * deep);
    }
}
