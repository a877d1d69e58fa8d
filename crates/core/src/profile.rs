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

/// `d_max` (m) checked against the closest approach `d0`: > 0 and above 1.01 d0.
fn checked_d_max(d0: f64, d_max: f64) -> Result<f64> {
    let d_max = Check::new("d_max", "m", d_max).positive()?;
    if d_max <= d0 * 1.01 {
        return Err(Error::OutOfRange {
            parameter: "d_max".into(),
            unit: "m",
            value: d_max,
            valid: format!("> 1.01 × closest_approach = {:e} m", d0 * 1.01),
        });
    }
    Ok(d_max)
}

/// `n` separations log-spaced from `d0` to `d_max` (m).
fn separations(d0: f64, d_max: f64, n: usize) -> Vec<f64> {
    let ratio = (d_max / d0).ln() / (n - 1) as f64;
    (0..n).map(|i| d0 * (ratio * i as f64).exp()).collect()
}

/// The extremum at index `i` of `energy` over `distance`, refined by a parabola, with
/// its energy in units of `kt`.
fn extremum_at(distance: &[f64], energy: &[f64], i: usize, kt: f64) -> Extremum {
    let (d, w) = refine(distance, energy, i);
    Extremum {
        distance: d,
        energy: w,
        energy_kt: w / kt,
    }
}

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
    let d_max = checked_d_max(d0, request.d_max)?;
    let pair = spec.pair_law(&particle, &other, &medium, geometry)?;
    // distance, energy and force of every family and the sum, per point
    crate::memory::check("points", request.points as f64, 16.0 * 8.0)?;
    let n = request.points;
    let distance = separations(d0, d_max, n);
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
    let extremum = |i: usize| extremum_at(&distance, &energy, i, kt);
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

/// The surface of a rough wall, as a profile request gives it ([`crate::colloid::rough`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum SurfaceSpec {
    /// Hemispherical asperities.
    Asperities {
        /// Asperity radius b, m.
        radius: f64,
        /// Surface density, 1/m².
        density: f64,
        /// Protrusions (true) or depressions.
        protrusions: bool,
        /// Seed of a random placement; None: a square lattice.
        seed: Option<u64>,
    },
    /// Disc-shaped patches of a second surface potential on a flat wall.
    Patches {
        /// Patch radius, m.
        radius: f64,
        /// Area fraction the patches cover.
        fraction: f64,
        /// The patches' surface potential, V.
        zeta: f64,
        /// Seed of a random placement; None: a square lattice.
        seed: Option<u64>,
    },
    /// A measured square height map, `heights[j * nx + i]` m at `spacing` m.
    HeightMap {
        /// Spacing of the map, m.
        spacing: f64,
        /// Points per side.
        nx: usize,
        /// Heights, m.
        heights: Vec<f64>,
    },
}

/// A profile of a sphere against a rough wall over many placements.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoughRequest {
    /// The smooth request (a wall: `other_radius` None); its `points` separations.
    pub profile: ProfileRequest,
    /// The wall's surface.
    pub surface: SurfaceSpec,
    /// Number of placements of the sphere over the surface (≥ 1).
    pub placements: usize,
    /// Seed of the placements.
    #[serde(default)]
    pub seed: u64,
}

/// Energies and forces of a sphere over a rough wall, one row per placement.
#[derive(Clone, Debug, PartialEq)]
pub struct RoughProfile {
    /// Separations from first contact, m: the gap between the sphere and the highest
    /// point of the wall under it, from the closest approach on (the same for every
    /// placement).
    pub distance: Vec<f64>,
    /// Where the sphere's axis sits, m.
    pub placements: Vec<(f64, f64)>,
    /// Per placement, the height above the base plane (m) at which the sphere touches:
    /// separation from the base plane = `touch` + `distance`.
    pub touch: Vec<f64>,
    /// Energy (J), placements × separations, row-major.
    pub energy: Vec<f64>,
    /// Force (N, positive repels), as `energy`.
    pub force: Vec<f64>,
    /// Per placement: the barrier (None without one) and the largest attractive force
    /// (N, ≥ 0).
    pub barrier: Vec<Option<Extremum>>,
    pub max_attractive_force: Vec<f64>,
    /// kT, J.
    pub thermal_energy: f64,
}

/// Most separations of a rough profile (each costs a surface integral per placement).
pub const MAX_ROUGH_POINTS: usize = 2000;

/// The profile of a sphere against a rough wall (SEI over the wall's height map,
/// [`crate::colloid::rough`]), for each of `request.placements` seeded placements.
pub fn rough_profile(request: &RoughRequest) -> Result<RoughProfile> {
    use crate::colloid::patchy::{FlatPlate, Patches, PatchyPlate};
    use crate::colloid::rough::{
        Asperities, HeightMap, Placement, RoughPlate, Surface, TexturedPlate, placements,
    };
    use rayon::prelude::*;

    let p = &request.profile;
    if p.other_radius.is_some() {
        return Err(Error::Invalid {
            parameter: "geometry".into(),
            reason: "a rough profile is of a sphere against a wall (sphere-plate)".into(),
        });
    }
    if !(16..=MAX_ROUGH_POINTS).contains(&p.points) {
        return Err(Error::OutOfRange {
            parameter: "points".into(),
            unit: "1",
            value: p.points as f64,
            valid: format!("16 to {MAX_ROUGH_POINTS} for a rough wall"),
        });
    }
    if !(1..=10_000).contains(&request.placements) {
        return Err(Error::OutOfRange {
            parameter: "placements".into(),
            unit: "1",
            value: request.placements as f64,
            valid: "1 to 10000".into(),
        });
    }
    let radius = Check::new("radius", "m", p.radius).open_closed(0.0, 1.0)?;
    let particle = p.particle.clone().validated()?;
    let wall = p.other.clone().validated()?;
    let medium = p.medium.resolve()?;
    let spec = p.interactions.clone().validated()?;
    let d0 = spec.closest_approach;
    let d_max = checked_d_max(d0, p.d_max)?;
    /// What the wall carries: a height texture, or charge patches with their potential.
    enum Texture {
        Rough(Box<dyn Surface>),
        Patchy(Patches, f64),
    }
    let placement =
        |seed: &Option<u64>| seed.map_or(Placement::Lattice, |seed| Placement::Random { seed });
    let texture = match &request.surface {
        SurfaceSpec::Asperities {
            radius: b,
            density,
            protrusions,
            seed,
        } => Texture::Rough(Box::new(Asperities::new(
            *b,
            *density,
            *protrusions,
            placement(seed),
        )?)),
        SurfaceSpec::HeightMap {
            spacing,
            nx,
            heights,
        } => Texture::Rough(Box::new(HeightMap::new(*spacing, *nx, heights.clone())?)),
        SurfaceSpec::Patches {
            radius: r,
            fraction,
            zeta,
            seed,
        } => Texture::Patchy(
            Patches::new(*r, *fraction, placement(seed))?,
            Check::new("patch zeta", "V", *zeta).finite()?,
        ),
    };
    let laws = spec.plate_laws(&particle, &wall, &medium, radius)?;
    let mut plates: Vec<(Box<dyn TexturedPlate + '_>, f64)> = Vec::new();
    for &(family, law, scale, range) in &laws {
        let plate: Box<dyn TexturedPlate + '_> = match &texture {
            Texture::Rough(s) => Box::new(RoughPlate::new(law, range, radius, s.as_ref(), d0)?),
            Texture::Patchy(pattern, zeta) if family == Family::Edl => {
                let patch = spec.patch_law(&particle, &wall, &medium, radius, *zeta)?;
                Box::new(PatchyPlate::new(law, patch, range, radius, pattern, d0)?)
            }
            Texture::Patchy(..) => Box::new(FlatPlate::new(law, radius, d0)?),
        };
        plates.push((plate, scale));
    }
    let period = match &texture {
        Texture::Rough(s) => s.period(),
        Texture::Patchy(pattern, _) => pattern.period(),
    };
    let n = p.points;
    let distance = separations(d0, d_max, n);
    let spots = placements(period, request.placements, request.seed);
    let kt = medium.thermal_energy();
    let touch: Vec<f64> = spots
        .par_iter()
        .map(|&xy| {
            plates
                .iter()
                .map(|(p, _)| p.touch(xy))
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .collect();
    let rows: Vec<(Vec<f64>, Vec<f64>)> = spots
        .par_iter()
        .zip(&touch)
        .map(|(&xy, &top)| {
            distance
                .iter()
                .map(|&d| {
                    plates.iter().fold((0.0, 0.0), |(u, f), (plate, scale)| {
                        let (du, df) = plate.at(top + d, xy);
                        (u + scale * du, f + scale * df)
                    })
                })
                .unzip()
        })
        .collect();
    let mut out = RoughProfile {
        distance,
        placements: spots,
        touch,
        energy: Vec::with_capacity(n * rows.len()),
        force: Vec::with_capacity(n * rows.len()),
        barrier: Vec::new(),
        max_attractive_force: Vec::new(),
        thermal_energy: kt,
    };
    for (energy, force) in rows {
        if let Some(k) = (0..n).find(|&k| !(energy[k].is_finite() && force[k].is_finite())) {
            return Err(Error::Invalid {
                parameter: "profile".into(),
                reason: format!(
                    "the energy or force is not finite at D = {:e} m",
                    out.distance[k]
                ),
            });
        }
        let i = argmax(&energy);
        out.barrier
            .push((energy[i] > 0.0).then(|| extremum_at(&out.distance, &energy, i, kt)));
        out.max_attractive_force
            .push((-force[argmin(&force)]).max(0.0));
        out.energy.extend(energy);
        out.force.extend(force);
    }
    Ok(out)
}
