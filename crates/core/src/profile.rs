//! The profile inspector (SPEC §8, "potential profiles"): W(D) and F(D) per family and in
//! total for a particle against a particle or a wall, and what a researcher reads off
//! them — energy barrier, secondary and primary minima, the force that breaks the bond
//! and the Stokes velocity 6πηa v that would supply it.

use serde::{Deserialize, Serialize};

use crate::colloid::{Family, PairGeometry};
use crate::error::{Check, Error, Result};
use crate::interactions::{InteractionSpec, PairParameters};
use crate::materials::Material;
use crate::properties::WaterConfig;

/// What to profile. Units SI.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProfileRequest {
    /// The particle.
    pub particle: Material,
    /// Its radius, m.
    pub radius: f64,
    /// The second particle or the wall.
    pub other: Material,
    /// Radius of the second particle, m; `None` profiles against a flat wall.
    #[serde(default)]
    pub other_radius: Option<f64>,
    /// The medium.
    pub medium: WaterConfig,
    /// Families and their parameters.
    #[serde(default)]
    pub interactions: InteractionSpec,
    /// Largest separation of the profile, m.
    #[serde(default = "default_d_max")]
    pub d_max: f64,
    /// Number of separations (log-spaced from the closest approach to `d_max`).
    #[serde(default = "default_points")]
    pub points: usize,
}

fn default_d_max() -> f64 {
    100e-9
}

fn default_points() -> usize {
    4000
}

/// A point of a profile: separation (m) and energy (J), with the energy in kT.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Extremum {
    /// Separation D, m.
    pub distance: f64,
    /// Energy W, J.
    pub energy: f64,
    /// Energy W / kT.
    pub energy_kt: f64,
}

/// W(D), F(D) of one family.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Component {
    /// The family.
    pub family: Family,
    /// Energy, J (scaled, clamped below the closest approach).
    pub energy: Vec<f64>,
    /// Force, N, positive repulsive.
    pub force: Vec<f64>,
}

/// A computed profile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Profile {
    /// Separations D, m (log-spaced, first = closest approach).
    pub distance: Vec<f64>,
    /// Total energy W, J.
    pub energy: Vec<f64>,
    /// Total force F, N, positive repulsive.
    pub force: Vec<f64>,
    /// Per family.
    pub components: Vec<Component>,
    /// kT at the medium's temperature, J.
    pub thermal_energy: f64,
    /// Viscosity of the medium, Pa s.
    pub viscosity: f64,
    /// Particle radius, m.
    pub radius: f64,
    /// Resolved law parameters.
    pub parameters: PairParameters,
    /// Highest maximum of W if positive (the energy barrier; at the closest approach
    /// when the profile is repulsive all the way in).
    pub barrier: Option<Extremum>,
    /// Deepest attractive minimum beyond the barrier.
    pub secondary_minimum: Option<Extremum>,
    /// Deepest minimum inside the barrier (or anywhere, without barrier), usually at the
    /// closest approach; `None` when the wall of repulsion reaches contact.
    pub primary_minimum: Option<Extremum>,
    /// Largest attractive force |F| (F < 0) anywhere: the force that breaks the primary bond, N.
    pub max_attractive_force: f64,
    /// Where it acts, m.
    pub max_attractive_force_distance: f64,
    /// Largest attractive force beyond the barrier (to leave the secondary minimum), N.
    pub secondary_max_attractive_force: f64,
    /// Stokes velocity v = F / (6π η a) that supplies `max_attractive_force`, m/s.
    pub stokes_velocity: f64,
}

/// Parabolic refinement of an extremum at grid index `i` in the variable ln D.
fn refine(x: &[f64], y: &[f64], i: usize) -> (f64, f64) {
    if i == 0 || i + 1 >= x.len() {
        return (x[i], y[i]);
    }
    let (u0, u1, u2) = (x[i - 1].ln(), x[i].ln(), x[i + 1].ln());
    let (y0, y1, y2) = (y[i - 1], y[i], y[i + 1]);
    let denom = (u0 - u1) * (u0 - u2) * (u1 - u2);
    let a = (u2 * (y1 - y0) + u1 * (y0 - y2) + u0 * (y2 - y1)) / denom;
    let b = (u2 * u2 * (y0 - y1) + u1 * u1 * (y2 - y0) + u0 * u0 * (y1 - y2)) / denom;
    if a == 0.0 {
        return (x[i], y[i]);
    }
    let u = (-b / (2.0 * a)).clamp(u0, u2);
    let c = y1 - a * u1 * u1 - b * u1;
    (u.exp(), a * u * u + b * u + c)
}

fn argmax(v: &[f64]) -> usize {
    v.iter()
        .enumerate()
        .fold(0, |best, (i, &x)| if x > v[best] { i } else { best })
}

fn argmin(v: &[f64]) -> usize {
    v.iter()
        .enumerate()
        .fold(0, |best, (i, &x)| if x < v[best] { i } else { best })
}

/// Most points a profile takes.
pub const MAX_POINTS: usize = 1_000_000;

/// Computes a profile.
pub fn profile(request: &ProfileRequest) -> Result<Profile> {
    // colloids: the laws' Derjaguin and Hamaker forms overflow for bodies of metres
    let radius = Check::new("radius", "m", request.radius).open_closed(0.0, 1.0)?;
    if let Some(a2) = request.other_radius {
        Check::new("other_radius", "m", a2).open_closed(0.0, 1.0)?;
    }
    let geometry = match request.other_radius {
        Some(a2) => PairGeometry::sphere_sphere(radius, a2)?,
        None => PairGeometry::sphere_plate(radius)?,
    };
    let particle = request.particle.clone().validated()?;
    let other = request.other.clone().validated()?;
    let medium = request.medium.resolve()?;
    let spec = request.interactions.clone().validated()?;
    // log-spaced from D_min to D_max: a million points resolve any law far below a
    // picometre; more only cost time and memory
    if !(16..=MAX_POINTS).contains(&request.points) {
        return Err(Error::OutOfRange {
            parameter: "points".into(),
            unit: "1",
            value: request.points as f64,
            valid: format!("16 to {MAX_POINTS}"),
        });
    }
    let d0 = spec.closest_approach;
    let d_max = Check::new("d_max", "m", request.d_max).positive()?;
    if d_max <= d0 * 1.01 {
        return Err(Error::OutOfRange {
            parameter: "d_max".into(),
            unit: "m",
            value: d_max,
            valid: format!("> 1.01 × closest_approach = {:e} m", d0 * 1.01),
        });
    }
    let pair = spec.pair_law(&particle, &other, &medium, geometry)?;
    // distance, energy and force of every family and the sum, per point
    crate::memory::check("points", request.points as f64, 16.0 * 8.0)?;
    let n = request.points;
    let ratio = (d_max / d0).ln() / (n - 1) as f64;
    let distance: Vec<f64> = (0..n).map(|i| d0 * (ratio * i as f64).exp()).collect();
    let energy: Vec<f64> = distance.iter().map(|&d| pair.law.energy(d)).collect();
    let force: Vec<f64> = distance.iter().map(|&d| pair.law.force(d)).collect();
    if let Some(k) = (0..n).find(|&k| !(energy[k].is_finite() && force[k].is_finite())) {
        return Err(Error::Invalid {
            parameter: "profile".into(),
            reason: format!(
                "the energy or force is not finite at D = {:e} m (energy {:e} J, force {:e} N): \
                 the inputs leave the laws' range",
                distance[k], energy[k], force[k]
            ),
        });
    }
    let components = pair
        .law
        .families()
        .map(|family| Component {
            family,
            energy: distance
                .iter()
                .map(|&d| pair.law.component_energy(family, d).unwrap_or(0.0))
                .collect(),
            force: distance
                .iter()
                .map(|&d| pair.law.component_force(family, d).unwrap_or(0.0))
                .collect(),
        })
        .collect();

    let kt = medium.thermal_energy();
    let extremum = |i: usize| {
        let (d, w) = refine(&distance, &energy, i);
        Extremum {
            distance: d,
            energy: w,
            energy_kt: w / kt,
        }
    };
    let i_max = argmax(&energy);
    let barrier = (energy[i_max] > 0.0).then(|| extremum(i_max));
    let (primary_minimum, secondary_minimum) = match barrier {
        Some(_) => {
            let inner = &energy[..=i_max];
            let i_p = argmin(inner);
            let primary = (i_p < i_max).then(|| extremum(i_p));
            let outer = &energy[i_max..];
            let i_s = i_max + argmin(outer);
            let secondary = (energy[i_s] < 0.0 && i_s + 1 < n).then(|| extremum(i_s));
            (primary, secondary)
        }
        None => (Some(extremum(argmin(&energy))), None),
    };
    let i_f = argmin(&force);
    let max_attractive_force = (-force[i_f]).max(0.0);
    let secondary_max_attractive_force = match barrier {
        Some(_) => (-force[i_max..].iter().cloned().fold(f64::INFINITY, f64::min)).max(0.0),
        None => 0.0,
    };
    let stokes_velocity =
        max_attractive_force / (6.0 * std::f64::consts::PI * medium.viscosity * radius);
    Ok(Profile {
        max_attractive_force_distance: distance[i_f],
        distance,
        energy,
        force,
        components,
        thermal_energy: kt,
        viscosity: medium.viscosity,
        radius,
        parameters: pair.parameters,
        barrier,
        secondary_minimum,
        primary_minimum,
        max_attractive_force,
        secondary_max_attractive_force,
        stokes_velocity,
    })
}
