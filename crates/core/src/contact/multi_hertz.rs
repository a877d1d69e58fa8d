//! Multi-Hertz contact of soft core–shell microgels, SPEC §1.4.
//!
//! With r the centre distance, the pair energy is a cascade of Hertz terms that switch on
//! as the parts overlap,
//! V(r) = Σ_k U_k (1 − r/σ_k)^{5/2} Θ(σ_k − r),  F = −dV/dr = Σ_k (5/2)(U_k/σ_k)(1 − r/σ_k)^{3/2},
//! stiffness d²V/dr² = Σ_k (15/4)(U_k/σ_k²)(1 − r/σ_k)^{1/2},
//! with σ_ss = σ_s (shells touch), σ_sc = (σ_s + σ_c)/2 (a shell touches a core) and
//! σ_cc = σ_c. Each strength is the Hertz energy of the two parts in contact (SPEC, made
//! consistent): U = (8/15) Y* √R* σ^{5/2}, 1/R* = 1/a_a + 1/a_b (part radii),
//! 1/Y* = (1 − ν_a²)/Y_a + (1 − ν_b²)/Y_b, so that each term is F = (4/3) Y* √R* δ^{3/2}
//! with δ = σ − r. Against a wall r is the centre-to-wall distance, σ the part radius,
//! R* = part radius and the wall's modulus enters Y*.

use serde::{Deserialize, Serialize};

use crate::error::{Check, Result};

/// A core–shell microgel: soft shell around a stiffer core.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Microgel {
    /// Shell (outer) diameter σ_s, m.
    pub shell_diameter: f64,
    /// Core diameter σ_c ≤ σ_s, m.
    pub core_diameter: f64,
    /// Young's modulus of the shell Y_s, Pa.
    pub shell_young: f64,
    /// Young's modulus of the core Y_c, Pa.
    pub core_young: f64,
    /// Poisson ratio ν of both parts.
    pub poisson: f64,
}

impl Microgel {
    /// Diameters > 0 m with core ≤ shell, moduli > 0 Pa, Poisson ratio in (−1, 0.5).
    pub fn new(
        shell_diameter: f64,
        core_diameter: f64,
        shell_young: f64,
        core_young: f64,
        poisson: f64,
    ) -> Result<Self> {
        let shell_diameter = Check::new("shell diameter", "m", shell_diameter).positive()?;
        let core_diameter =
            Check::new("core diameter", "m", core_diameter).open_closed(0.0, shell_diameter)?;
        let shell_young = Check::new("shell Young's modulus", "Pa", shell_young).positive()?;
        let core_young = Check::new("core Young's modulus", "Pa", core_young).positive()?;
        let poisson = Check::new("Poisson ratio", "1", poisson).between_open(-1.0, 0.5)?;
        Ok(Self {
            shell_diameter,
            core_diameter,
            shell_young,
            core_young,
            poisson,
        })
    }

    /// The study's reference microgel: σ_s = 5 µm, σ_c = 4.15 µm, Y_s = 100 kPa,
    /// Y_c = 1000 kPa, ν = 0.3.
    pub fn reference() -> Self {
        Self {
            shell_diameter: 5e-6,
            core_diameter: 4.15e-6,
            shell_young: 100e3,
            core_young: 1000e3,
            poisson: 0.3,
        }
    }
}

/// Effective modulus Y*, 1/Y* = (1 − ν1²)/Y1 + (1 − ν2²)/Y2 (Pa); Y2 = ∞ is a rigid body.
pub fn effective_modulus(y1: f64, nu1: f64, y2: f64, nu2: f64) -> f64 {
    1.0 / ((1.0 - nu1 * nu1) / y1 + (1.0 - nu2 * nu2) / y2)
}

/// Effective radius R*, 1/R* = 1/r1 + 1/r2 (m); r2 = ∞ is a plane (R* = r1).
pub fn effective_radius(r1: f64, r2: f64) -> f64 {
    1.0 / (1.0 / r1 + 1.0 / r2)
}

/// Hertz strength U = (8/15) Y* √R* σ^{5/2} (J) of parts of moduli `y1`, `y2`, Poisson
/// ratios `nu1`, `nu2` and radii `r1`, `r2` (`r2` = `f64::INFINITY` for a plane), in
/// contact at centre distance `sigma`.
pub fn hertz_strength(y1: f64, nu1: f64, y2: f64, nu2: f64, r1: f64, r2: f64, sigma: f64) -> f64 {
    8.0 / 15.0
        * effective_modulus(y1, nu1, y2, nu2)
        * effective_radius(r1, r2).sqrt()
        * sigma.powf(2.5)
}

/// One Hertz term U (1 − r/σ)^{5/2} Θ(σ − r).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HertzTerm {
    /// Strength U, J.
    pub strength: f64,
    /// Centre distance σ at which the term switches on, m.
    pub sigma: f64,
}

impl HertzTerm {
    /// Relative overlap 1 − r/σ, or None when the term is off (r ≥ σ).
    fn overlap(&self, r: f64) -> Option<f64> {
        (r < self.sigma).then(|| 1.0 - r / self.sigma)
    }

    /// Energy U (1 − r/σ)^{5/2}, J.
    pub fn energy(&self, r: f64) -> f64 {
        self.overlap(r)
            .map_or(0.0, |x| self.strength * x * x * x.sqrt())
    }

    /// Force −dV/dr = (5/2)(U/σ)(1 − r/σ)^{3/2}, N, repulsive positive.
    pub fn force(&self, r: f64) -> f64 {
        self.overlap(r)
            .map_or(0.0, |x| 2.5 * self.strength / self.sigma * x * x.sqrt())
    }

    /// Stiffness d²V/dr² = (15/4)(U/σ²)(1 − r/σ)^{1/2}, N/m.
    pub fn stiffness(&self, r: f64) -> f64 {
        self.overlap(r).map_or(0.0, |x| {
            3.75 * self.strength / (self.sigma * self.sigma) * x.sqrt()
        })
    }
}

/// A cascade of Hertz terms in the centre distance r.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MultiHertz {
    terms: Vec<HertzTerm>,
}

impl MultiHertz {
    /// A cascade of given terms (strengths ≥ 0 J, switch-on distances > 0 m).
    pub fn new(terms: Vec<HertzTerm>) -> Result<Self> {
        for t in &terms {
            Check::new("Hertz strength", "J", t.strength).non_negative()?;
            Check::new("Hertz switch-on distance", "m", t.sigma).positive()?;
        }
        Ok(Self { terms })
    }

    /// Two identical microgels: shell–shell, shell–core and core–core terms.
    pub fn pair(gel: &Microgel) -> Self {
        let (ss, sc) = (gel.shell_diameter, gel.core_diameter);
        let (ys, yc, nu) = (gel.shell_young, gel.core_young, gel.poisson);
        let (a_s, a_c) = (0.5 * ss, 0.5 * sc);
        let s_sc = 0.5 * (ss + sc);
        let terms = vec![
            HertzTerm {
                strength: hertz_strength(ys, nu, ys, nu, a_s, a_s, ss),
                sigma: ss,
            },
            HertzTerm {
                strength: hertz_strength(ys, nu, yc, nu, a_s, a_c, s_sc),
                sigma: s_sc,
            },
            HertzTerm {
                strength: hertz_strength(yc, nu, yc, nu, a_c, a_c, sc),
                sigma: sc,
            },
        ];
        Self { terms }
    }

    /// A microgel and a flat wall of modulus `wall_young` (> 0 Pa) and Poisson ratio
    /// `wall_poisson` (in (−1, 0.5)): shell–wall and core–wall terms, r = centre-to-wall
    /// distance.
    pub fn wall(gel: &Microgel, wall_young: f64, wall_poisson: f64) -> Result<Self> {
        let yw = Check::new("wall Young's modulus", "Pa", wall_young).positive()?;
        let nw = Check::new("wall Poisson ratio", "1", wall_poisson).between_open(-1.0, 0.5)?;
        let (a_s, a_c) = (0.5 * gel.shell_diameter, 0.5 * gel.core_diameter);
        let nu = gel.poisson;
        let terms = vec![
            HertzTerm {
                strength: hertz_strength(gel.shell_young, nu, yw, nw, a_s, f64::INFINITY, a_s),
                sigma: a_s,
            },
            HertzTerm {
                strength: hertz_strength(gel.core_young, nu, yw, nw, a_c, f64::INFINITY, a_c),
                sigma: a_c,
            },
        ];
        Ok(Self { terms })
    }

    /// The terms.
    pub fn terms(&self) -> &[HertzTerm] {
        &self.terms
    }

    /// Largest switch-on distance: the centre distance of first contact, m (0 if no terms).
    pub fn contact_distance(&self) -> f64 {
        self.terms.iter().map(|t| t.sigma).fold(0.0, f64::max)
    }

    /// Energy V(r), J.
    pub fn energy(&self, r: f64) -> f64 {
        self.terms.iter().map(|t| t.energy(r)).sum()
    }

    /// Force −dV/dr, N, repulsive positive.
    pub fn force(&self, r: f64) -> f64 {
        self.terms.iter().map(|t| t.force(r)).sum()
    }

    /// Stiffness dF/d(−r) = d²V/dr², N/m (for time-step estimates).
    pub fn stiffness(&self, r: f64) -> f64 {
        self.terms.iter().map(|t| t.stiffness(r)).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const PDMS: (f64, f64) = (8.7e6, 0.45);

    fn wall() -> MultiHertz {
        MultiHertz::wall(&Microgel::reference(), PDMS.0, PDMS.1).unwrap()
    }

    #[test]
    fn reference_pair_strengths() {
        // ss: 2 Y σ³/(15(1−ν²)) = 2·1e5·(5e-6)³/(15·0.91) = 1.8315018e-12 J.
        // sc: a_s = 2.5 µm, a_c = 2.075 µm, R* = 1.133880 µm, Y* = 1/(0.91e-5 + 0.91e-6)
        //     = 99 900.1 Pa, σ = 4.575 µm: U = 8/15·Y*·√R*·σ^2.5 = 2.5399543e-12 J.
        // cc: 2·1e6·(4.15e-6)³/13.65 = 1.0472289e-11 J. Tolerance 1e-7 (8 digits above).
        let mh = MultiHertz::pair(&Microgel::reference());
        let expected = [
            (1.831_501_8e-12, 5e-6),
            (2.539_954_3e-12, 4.575e-6),
            (1.047_228_9e-11, 4.15e-6),
        ];
        assert_eq!(mh.terms().len(), 3);
        for (t, (u, s)) in mh.terms().iter().zip(expected) {
            assert_relative_eq!(t.strength, u, max_relative = 1e-7);
            assert_relative_eq!(t.sigma, s, max_relative = 1e-15);
        }
        assert_eq!(mh.contact_distance(), 5e-6);
    }

    #[test]
    fn identical_parts_give_the_study_strength() {
        for (y, nu, s) in [(1e5, 0.3, 5e-6), (3.6e9, 0.45, 4.2e-6), (1e6, -0.2, 1e-6)] {
            let u = hertz_strength(y, nu, y, nu, 0.5 * s, 0.5 * s, s);
            assert_relative_eq!(
                u,
                2.0 * y * s.powi(3) / (15.0 * (1.0 - nu * nu)),
                max_relative = 1e-14
            );
        }
    }

    #[test]
    fn reference_wall_strengths() {
        // sw: Y* = 1/(0.91/1e5 + (1 − 0.45²)/8.7e6) = 98 997.7 Pa, R* = σ = 2.5 µm:
        //     U = 8/15·Y*·(2.5e-6)³ = 9.0661831e-13 J; cw (Y = 1e6 Pa, 2.075 µm) 4.7569634e-12 J.
        let w = wall();
        assert_relative_eq!(w.terms()[0].strength, 9.066_183_1e-13, max_relative = 1e-7);
        assert_relative_eq!(w.terms()[1].strength, 4.756_963_4e-12, max_relative = 1e-7);
        assert_eq!(w.contact_distance(), 2.5e-6);
    }

    #[test]
    fn single_term_is_the_ordinary_hertz_law() {
        // Unequal hard spheres (polystyrene 3.6 GPa on glass-like 60 GPa), a1 = 2.1 µm, a2 = 1 µm.
        let (y1, nu1, y2, nu2, a1, a2) = (3.6e9, 0.35, 6e10, 0.22, 2.1e-6, 1e-6);
        let sigma = a1 + a2;
        let mh = MultiHertz::new(vec![HertzTerm {
            strength: hertz_strength(y1, nu1, y2, nu2, a1, a2, sigma),
            sigma,
        }])
        .unwrap();
        let ys = effective_modulus(y1, nu1, y2, nu2);
        let rs = a1 * a2 / (a1 + a2);
        for delta in [1e-10, 1e-8, 3e-8] {
            let r = sigma - delta;
            let hertz = 4.0 / 3.0 * ys * rs.sqrt() * delta.powf(1.5);
            assert_relative_eq!(mh.force(r), hertz, max_relative = 1e-6);
            assert_relative_eq!(
                mh.stiffness(r),
                2.0 * ys * (rs * delta).sqrt(),
                max_relative = 1e-6
            );
        }
        // Against a wall, between core and shell contact only the shell term acts:
        // F = 4/3 Y*_sw √a_s δ^{3/2}.
        let gel = Microgel::reference();
        let ys = effective_modulus(gel.shell_young, gel.poisson, PDMS.0, PDMS.1);
        let delta: f64 = 0.2e-6;
        let hertz = 4.0 / 3.0 * ys * 2.5e-6f64.sqrt() * delta.powf(1.5);
        assert_relative_eq!(wall().force(2.5e-6 - delta), hertz, max_relative = 1e-12);
    }

    fn distances(mh: &MultiHertz) -> Vec<f64> {
        let top = mh.contact_distance();
        (1..60)
            .map(|k| top * (1.0 - 0.4 * f64::from(k) / 60.0) + 1e-12)
            .collect()
    }

    #[test]
    fn force_is_minus_energy_gradient_and_stiffness_its_derivative() {
        for mh in [MultiHertz::pair(&Microgel::reference()), wall()] {
            for r in distances(&mh) {
                let h = 1e-12;
                let force = -(mh.energy(r + h) - mh.energy(r - h)) / (2.0 * h);
                let stiffness = -(mh.force(r + h) - mh.force(r - h)) / (2.0 * h);
                // Near a switch-on the stiffness ∝ √overlap is steep; 1e-5 covers it
                // (h ≪ the distance 1e-12 + k·σ/150 of every sample to a σ_k).
                assert_relative_eq!(mh.force(r), force, max_relative = 1e-6);
                assert_relative_eq!(mh.stiffness(r), stiffness, max_relative = 1e-5);
            }
        }
    }

    #[test]
    fn continuous_at_each_switch_on() {
        for mh in [MultiHertz::pair(&Microgel::reference()), wall()] {
            let deep = mh.force(0.6 * mh.contact_distance());
            for t in mh.terms() {
                let (inside, outside) = (t.sigma * (1.0 - 1e-10), t.sigma * (1.0 + 1e-10));
                // The switching term starts from zero: (5/2)(U/σ)(1e-10)^{3/2} ~ 1e-15 of
                // its scale, against an O(1) jump if it did not.
                assert!(
                    t.force(inside) <= 1e-12 * deep && t.energy(inside) <= 1e-12 * deep * t.sigma
                );
                // The total changes over the 2e-10 σ step only by the other terms' slopes,
                // ≈ 1.5 · 2e-10 σ / (their overlap ≳ 0.08 σ) ≈ 4e-9 relative.
                assert!((mh.force(inside) - mh.force(outside)).abs() <= 1e-8 * deep);
                assert!((mh.energy(inside) - mh.energy(outside)).abs() <= 1e-8 * deep * t.sigma);
                assert_eq!(t.force(t.sigma), 0.0);
                assert_eq!(t.energy(t.sigma), 0.0);
            }
            assert_eq!(mh.force(mh.contact_distance() * 1.01), 0.0);
        }
    }

    #[test]
    fn invalid_inputs_name_the_parameter() {
        let msg = Microgel::new(5e-6, 6e-6, 1e5, 1e6, 0.3)
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("core diameter") && msg.contains("<= 0.000005 m"),
            "{msg}"
        );
        let msg = Microgel::new(5e-6, 4e-6, 1e5, 1e6, 0.5)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("Poisson ratio"), "{msg}");
        let msg = Microgel::new(5e-6, 4e-6, -1e5, 1e6, 0.3)
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("shell Young's modulus") && msg.contains("> 0 Pa"),
            "{msg}"
        );
        let msg = Microgel::new(0.0, 4e-6, 1e5, 1e6, 0.3)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("shell diameter"), "{msg}");
        let msg = MultiHertz::wall(&Microgel::reference(), 0.0, 0.3)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("wall Young's modulus"), "{msg}");
        let msg = MultiHertz::new(vec![HertzTerm {
            strength: 1e-12,
            sigma: 0.0,
        }])
        .unwrap_err()
        .to_string();
        assert!(msg.contains("Hertz switch-on distance"), "{msg}");
        assert!(Microgel::new(5e-6, 5e-6, 1e5, 1e5, 0.3).is_ok());
        assert_eq!(
            Microgel::new(5e-6, 4.15e-6, 100e3, 1000e3, 0.3).unwrap(),
            Microgel::reference()
        );
    }
}
