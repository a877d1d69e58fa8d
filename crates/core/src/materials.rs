//! Materials: dielectric/optical data (Lifshitz), van Oss surface-tension components,
//! zeta-potential model and the mechanical properties the contact laws need, with the
//! built-in library of SPEC §4. Every number is a public field and can be overridden.

use serde::{Deserialize, Serialize};

use crate::colloid::acid_base::SurfaceTension;
use crate::error::{Check, Error, Result};
use crate::properties::electrolyte::{grahame_potential, titration_charge_density};
use crate::properties::{Optical, Water, ZetaModel};
use crate::units::kelvin;

/// Mechanical properties used by the contact laws (SPEC §1, §4).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mechanical {
    /// Young's modulus Y, Pa.
    pub young: f64,
    /// Poisson ratio ν, in (−1, 0.5).
    pub poisson: f64,
    /// Coefficient of restitution e, in (0, 1].
    pub restitution: f64,
    /// Sliding friction coefficient μ, ≥ 0.
    pub friction: f64,
    /// Rolling friction coefficient μ_r, ≥ 0.
    pub rolling_friction: f64,
    /// Density, kg/m³ (for walls it enters nothing; walls have infinite mass).
    pub density: f64,
}

impl Mechanical {
    /// Checks every field against its physical range.
    pub fn validated(self, material: &str) -> Result<Self> {
        let p = |f: &str| format!("{material}.{f}");
        Check::new(&p("young"), "Pa", self.young).positive()?;
        Check::new(&p("poisson"), "1", self.poisson).between_open(-1.0, 0.5)?;
        Check::new(&p("restitution"), "1", self.restitution).open_closed(0.0, 1.0)?;
        Check::new(&p("friction"), "1", self.friction).non_negative()?;
        Check::new(&p("rolling_friction"), "1", self.rolling_friction).non_negative()?;
        Check::new(&p("density"), "kg/m^3", self.density).positive()?;
        Ok(self)
    }
}

/// A solid material: particle or wall.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Short name ("aps", "pdms", ... or the user's).
    pub name: String,
    /// Dielectric and optical data for the Lifshitz Hamaker constant.
    pub optical: Optical,
    /// Van Oss components γ^LW, γ⁺, γ⁻, J/m².
    pub surface_tension: SurfaceTension,
    /// Zeta potential model (ψ ≈ ζ).
    pub zeta: ZetaModel,
    /// Titration equivalence E_t, mol/kg; when set the surface potential follows from
    /// Grahame's equation instead of the zeta model (SPEC §2.3).
    #[serde(default)]
    pub titration: Option<f64>,
    /// Contact mechanics.
    pub mechanical: Mechanical,
}

/// Checks van Oss components (finite, ≥ 0).
pub fn checked_surface_tension(s: SurfaceTension, material: &str) -> Result<SurfaceTension> {
    Check::new(&format!("{material}.surface_tension.lw"), "J/m^2", s.lw).non_negative()?;
    Check::new(&format!("{material}.surface_tension.plus"), "J/m^2", s.plus).non_negative()?;
    Check::new(
        &format!("{material}.surface_tension.minus"),
        "J/m^2",
        s.minus,
    )
    .non_negative()?;
    Ok(s)
}

impl Material {
    /// Checks every number of the material.
    pub fn validated(self) -> Result<Self> {
        if self.name.trim().is_empty() {
            return Err(Error::Invalid {
                parameter: "material.name".into(),
                reason: "must not be empty".into(),
            });
        }
        self.optical.validated(&self.name)?;
        checked_surface_tension(self.surface_tension, &self.name)?;
        self.zeta.validated()?;
        if let Some(t) = self.titration {
            Check::new(&format!("{}.titration", self.name), "mol/kg", t).positive()?;
        }
        self.mechanical.validated(&self.name)?;
        Ok(self)
    }

    /// Surface potential ψ (V) in `medium` for a particle of `radius` (m; used only by
    /// the titration route): Grahame from the titration charge if set, else ζ(c, T).
    pub fn surface_potential(&self, medium: &Water, radius: f64) -> Result<f64> {
        match self.titration {
            Some(et) => {
                let sigma = titration_charge_density(self.mechanical.density, radius, et)?;
                // the titrated groups carry the sign of the zeta model
                let sign = self
                    .zeta
                    .evaluate(medium.salt, medium.temperature)?
                    .signum();
                grahame_potential(
                    sign * sigma,
                    medium.permittivity,
                    medium.temperature,
                    medium.salt,
                )
            }
            None => self.zeta.evaluate(medium.salt, medium.temperature),
        }
    }
}

/// Names of the built-in solids, in the order of SPEC §4.
pub const LIBRARY: [&str; 4] = ["aps", "cps", "pdms", "pa"];

/// Polystyrene's mechanics for the studies (SPEC §4): Y = 3.6 GPa, ν = 0.45, e = 0.95,
/// μ = 0.5, μ_r = 0.01, ρ = 1000 kg/m³.
const POLYSTYRENE: Mechanical = Mechanical {
    young: 3.6e9,
    poisson: 0.45,
    restitution: 0.95,
    friction: 0.5,
    rolling_friction: 0.01,
    density: 1000.0,
};

/// Polystyrene's optics (SPEC §4): ν_e = 2.3e15 Hz, ε = 2.55, n = 1.557, dn/dT = −1.42e-4 /K.
const POLYSTYRENE_OPTICS: Optical = Optical {
    absorption_frequency: 2.3e15,
    permittivity: 2.55,
    refractive_index: 1.557,
    dn_dt: -1.42e-4,
};

/// A built-in material by name (case-insensitive; "polyamide" and "polydimethylsiloxane"
/// are accepted as aliases). Values from SPEC §4.
pub fn get(name: &str) -> Result<Material> {
    let key = name.trim().to_ascii_lowercase();
    let m = match key.as_str() {
        "aps" | "anionic_polystyrene" => Material {
            name: "aps".into(),
            optical: POLYSTYRENE_OPTICS,
            surface_tension: SurfaceTension::from_mj(42.0, 0.57, 5.27),
            zeta: ZetaModel::LogLinear {
                alpha1: 5.8,
                alpha2: 44.96,
                beta: 0.39e-2,
                t0: kelvin(25.0),
            },
            titration: None,
            mechanical: POLYSTYRENE,
        },
        // SPEC §4 (corrected signs): ζ = −(−11.3 + 27.1 log10 c) mV, positive, falling with T.
        "cps" | "cationic_polystyrene" => Material {
            name: "cps".into(),
            optical: POLYSTYRENE_OPTICS,
            surface_tension: SurfaceTension::from_mj(42.0, 0.4, 1.0),
            zeta: ZetaModel::LogLinear {
                alpha1: 11.3,
                alpha2: -27.1,
                beta: -1.5e-2,
                t0: kelvin(20.0),
            },
            titration: None,
            mechanical: POLYSTYRENE,
        },
        "pdms" | "polydimethylsiloxane" => Material {
            name: "pdms".into(),
            optical: Optical {
                absorption_frequency: 2.8e15,
                permittivity: 2.75,
                refractive_index: 1.41,
                dn_dt: -4.5e-4,
            },
            surface_tension: SurfaceTension::from_mj(22.9, 0.0, 3.05),
            zeta: ZetaModel::LogLinear {
                alpha1: 6.8,
                alpha2: 29.8,
                beta: 0.25e-2,
                t0: kelvin(20.0),
            },
            titration: None,
            // SPEC §4: Y_PDMS = 8.7 MPa, ν = 0.45; restitution and friction as the particles'.
            mechanical: Mechanical {
                young: 8.7e6,
                density: 965.0,
                ..POLYSTYRENE
            },
        },
        "pa" | "polyamide" => Material {
            name: "pa".into(),
            optical: Optical {
                absorption_frequency: 3.0e15,
                permittivity: 3.6,
                refractive_index: 1.565,
                dn_dt: -1.0e-4,
            },
            surface_tension: SurfaceTension::from_mj(36.4, 0.02, 21.6),
            zeta: ZetaModel::LogLinear {
                alpha1: -7.61,
                alpha2: -14.55,
                beta: 0.0,
                t0: kelvin(20.0),
            },
            titration: None,
            // SPEC gives no mechanics for polyamide: textbook nylon-6,6 values
            // (Y ≈ 2.5 GPa, ν = 0.4, ρ = 1140 kg/m³).
            mechanical: Mechanical {
                young: 2.5e9,
                poisson: 0.4,
                density: 1140.0,
                ..POLYSTYRENE
            },
        },
        _ => {
            return Err(Error::UnknownMaterial {
                name: name.to_string(),
                known: LIBRARY.join(", "),
            });
        }
    };
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn library_is_complete_and_valid() {
        for n in LIBRARY {
            let m = get(n).unwrap().validated().unwrap();
            assert_eq!(m.name, n);
        }
        assert_eq!(get("Polyamide").unwrap().name, "pa");
    }

    #[test]
    fn unknown_name_lists_known_ones() {
        let e = get("teflon").unwrap_err().to_string();
        assert!(
            e.contains("teflon") && e.contains("aps") && e.contains("pdms"),
            "{e}"
        );
    }

    #[test]
    fn zeta_signs_follow_spec() {
        let w50 = Water::new(kelvin(20.0), 50.0).unwrap();
        assert!(get("aps").unwrap().surface_potential(&w50, 2.1e-6).unwrap() < 0.0);
        assert!(
            get("pdms")
                .unwrap()
                .surface_potential(&w50, 2.1e-6)
                .unwrap()
                < 0.0
        );
        let w10 = Water::new(kelvin(20.0), 10.0).unwrap();
        let cps20 = get("cps").unwrap().surface_potential(&w10, 2.1e-6).unwrap();
        // 11.3 + 54.2 = 65.5 mV at 10 mM, 20 °C
        assert_relative_eq!(cps20, 65.5e-3, max_relative = 1e-9);
        let w10_80 = Water::new(kelvin(80.0), 10.0).unwrap();
        let cps80 = get("cps")
            .unwrap()
            .surface_potential(&w10_80, 2.1e-6)
            .unwrap();
        // × (1 − 0.015 · 60) = × 0.1
        assert_relative_eq!(cps80, 6.55e-3, max_relative = 1e-9);
    }

    #[test]
    fn titration_route_uses_grahame() {
        let mut ps = get("aps").unwrap();
        ps.titration = Some(4e-4); // 0.4 µeq/g
        let w = Water::new(kelvin(20.0), 100.0).unwrap();
        let psi = ps.surface_potential(&w, 2.5e-6).unwrap();
        let sigma = titration_charge_density(1000.0, 2.5e-6, 4e-4).unwrap();
        let expected = -grahame_potential(sigma, w.permittivity, w.temperature, w.salt).unwrap();
        assert_relative_eq!(psi, expected, max_relative = 1e-12);
        assert!(psi < 0.0);
    }

    #[test]
    fn mechanical_ranges_are_enforced() {
        let bad = |f: fn(&mut Mechanical)| {
            let mut m = get("aps").unwrap();
            f(&mut m.mechanical);
            m.validated().unwrap_err().to_string()
        };
        assert!(bad(|m| m.poisson = 0.5).contains("aps.poisson"));
        assert!(bad(|m| m.poisson = -1.0).contains("strictly between -1 and 0.5"));
        assert!(bad(|m| m.restitution = 0.0).contains("aps.restitution"));
        assert!(bad(|m| m.restitution = 1.2).contains("<= 1"));
        assert!(bad(|m| m.young = -3.0).contains("aps.young"));
        assert!(bad(|m| m.density = f64::INFINITY).contains("aps.density"));
    }
}
