//! Rough walls by surface element integration over a height map (after Hoek & Elimelech,
//! Langmuir 19, 2003, and Bhattacharjee, Ko & Elimelech, Langmuir 14, 1998): each element
//! of the sphere's projected disc faces the wall at its own gap, the sphere's height there
//! minus the wall's,
//!
//!   g(x, y) = D + (a − √(a² − r²)) − η(x₀ + x, y₀ + y),  r² = x² + y²,
//!
//! with η the wall's height above its base plane (D is measured from that plane), and
//!
//!   U(D) = U_smooth(D) + Σ_elements [E(max(g, D₀)) − E(D + a − √(a² − r²))] ΔA,
//!
//! U_smooth the closed sphere–plate SEI form ([`super::sei`]); F the same with the
//! disjoining pressure. The correction is summed over the disc where roughness can matter,
//! r ≤ R = min(a, √(2a ℓ_c)) with ℓ_c = the law's range plus the largest asperity height;
//! a local gap below the closest approach D₀ is held there, as the smooth laws are. The
//! sphere's far hemisphere is taken as smooth (its gaps exceed 2a − η).
//!
//! Surfaces: hemispherical asperities (protrusions or depressions) of radius b placed at
//! random (seeded) or on a square lattice at a surface density, on a periodic patch; or a
//! measured height map (periodic, bilinear). The interaction depends on where the sphere
//! sits (x₀, y₀): [`placements`] gives it over many placements, for the mean and spread a
//! profile reports, each from where the sphere first touches the wall
//! ([`RoughPlate::touch`]): a sphere cannot come nearer than its closest approach to the
//! highest point under it.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

use super::sei::{PlateLaw, SurfaceElement};
use super::{PairGeometry, SurfaceForce};
use crate::error::{Check, Error, Result};

/// A wall's height above its base plane, m, periodic in x and y.
pub trait Surface: Send + Sync {
    /// η(x, y), m.
    fn height(&self, x: f64, y: f64) -> f64;
    /// The largest |η|, m.
    fn max_height(&self) -> f64;
    /// Period of the surface in x and y, m.
    fn period(&self) -> f64;
    /// Smallest lateral feature, m (the integration grid resolves it).
    fn feature(&self) -> f64;
}

/// Hemispherical asperities of radius `b` centred on the base plane (protrusions, or
/// depressions below it), on a periodic square patch.
#[derive(Clone, Debug)]
pub struct Asperities {
    radius: f64,
    sign: f64,
    period: f64,
    /// Cell list of the centres, `cells × cells` cells of edge ≥ b.
    cells: usize,
    bins: Vec<Vec<[f64; 2]>>,
}

/// How asperities are placed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Placement {
    /// Uniformly at random (seeded; they may overlap, as deposited features do).
    Random {
        /// Seed of the placement.
        seed: u64,
    },
    /// On a square lattice.
    Lattice,
}

impl Asperities {
    /// Asperities of `radius` b (> 0 m) at surface `density` (> 0 per m², below 1/b²),
    /// protruding (`protrusions`) or recessed, placed by `placement` on a patch holding
    /// at least 64 of them.
    pub fn new(radius: f64, density: f64, protrusions: bool, placement: Placement) -> Result<Self> {
        let b = Check::new("asperity radius", "m", radius).positive()?;
        let n_a = Check::new("asperity density", "1/m^2", density).positive()?;
        if n_a * b * b >= 1.0 {
            return Err(Error::OutOfRange {
                parameter: "asperity density".into(),
                unit: "1/m^2",
                value: n_a,
                valid: format!("below 1/b² = {:e} (radius {b:e} m)", 1.0 / (b * b)),
            });
        }
        // a patch of at least 64 asperities and 8 radii a side
        let side = ((64.0 / n_a).sqrt()).max(8.0 * b);
        let count = (n_a * side * side).round().max(1.0) as usize;
        let centres: Vec<[f64; 2]> = match placement {
            Placement::Random { seed } => {
                let mut rng = Pcg64::seed_from_u64(seed);
                (0..count)
                    .map(|_| [rng.random::<f64>() * side, rng.random::<f64>() * side])
                    .collect()
            }
            Placement::Lattice => {
                let per = (count as f64).sqrt().round().max(1.0) as usize;
                let pitch = side / per as f64;
                (0..per * per)
                    .map(|k| {
                        [
                            ((k % per) as f64 + 0.5) * pitch,
                            ((k / per) as f64 + 0.5) * pitch,
                        ]
                    })
                    .collect()
            }
        };
        let cells = ((side / b).floor() as usize).clamp(1, 1024);
        let mut bins = vec![Vec::new(); cells * cells];
        for c in &centres {
            let (i, j) = Self::cell_of(c[0], c[1], side, cells);
            bins[j * cells + i].push(*c);
        }
        Ok(Self {
            radius: b,
            sign: if protrusions { 1.0 } else { -1.0 },
            period: side,
            cells,
            bins,
        })
    }

    fn cell_of(x: f64, y: f64, side: f64, cells: usize) -> (usize, usize) {
        let f = |v: f64| (((v.rem_euclid(side)) / side * cells as f64) as usize).min(cells - 1);
        (f(x), f(y))
    }
}

impl Surface for Asperities {
    fn height(&self, x: f64, y: f64) -> f64 {
        let (side, b) = (self.period, self.radius);
        let (x, y) = (x.rem_euclid(side), y.rem_euclid(side));
        let (ci, cj) = Self::cell_of(x, y, side, self.cells);
        let n = self.cells as isize;
        let mut best = 0.0f64;
        for dj in -1..=1isize {
            for di in -1..=1isize {
                let i = (ci as isize + di).rem_euclid(n) as usize;
                let j = (cj as isize + dj).rem_euclid(n) as usize;
                for c in &self.bins[j * self.cells + i] {
                    let mut dx = x - c[0];
                    let mut dy = y - c[1];
                    dx -= side * (dx / side).round();
                    dy -= side * (dy / side).round();
                    let r2 = dx * dx + dy * dy;
                    if r2 < b * b {
                        best = best.max((b * b - r2).sqrt());
                    }
                }
            }
        }
        self.sign * best
    }

    fn max_height(&self) -> f64 {
        self.radius
    }

    fn period(&self) -> f64 {
        self.period
    }

    fn feature(&self) -> f64 {
        self.radius
    }
}

/// A measured height map: `heights[j * nx + i]` (m) at (i, j) × `spacing` (m), periodic,
/// interpolated bilinearly.
#[derive(Clone, Debug)]
pub struct HeightMap {
    spacing: f64,
    nx: usize,
    heights: Vec<f64>,
    max: f64,
}

impl HeightMap {
    /// A square map of `nx × nx` heights (m, finite; their mean is taken as the base
    /// plane) at `spacing` (> 0 m).
    pub fn new(spacing: f64, nx: usize, heights: Vec<f64>) -> Result<Self> {
        let spacing = Check::new("height map spacing", "m", spacing).positive()?;
        if nx < 2 || heights.len() != nx * nx {
            return Err(Error::Invalid {
                parameter: "height map".into(),
                reason: format!(
                    "{} heights for a square map of {nx} × {nx} (at least 2 × 2)",
                    heights.len()
                ),
            });
        }
        if let Some(k) = heights.iter().position(|h| !h.is_finite()) {
            return Err(Error::Invalid {
                parameter: "height map".into(),
                reason: format!("height {k} is not finite"),
            });
        }
        let mean = heights.iter().sum::<f64>() / heights.len() as f64;
        let heights: Vec<f64> = heights.iter().map(|h| h - mean).collect();
        let max = heights.iter().fold(0.0f64, |m, h| m.max(h.abs()));
        Ok(Self {
            spacing,
            nx,
            heights,
            max,
        })
    }
}

impl Surface for HeightMap {
    fn height(&self, x: f64, y: f64) -> f64 {
        let n = self.nx;
        let (u, v) = (x / self.spacing, y / self.spacing);
        let (i0, j0) = (u.floor(), v.floor());
        let (fu, fv) = (u - i0, v - j0);
        let at = |i: f64, j: f64| {
            let i = (i as i64).rem_euclid(n as i64) as usize;
            let j = (j as i64).rem_euclid(n as i64) as usize;
            self.heights[j * n + i]
        };
        let (h00, h10) = (at(i0, j0), at(i0 + 1.0, j0));
        let (h01, h11) = (at(i0, j0 + 1.0), at(i0 + 1.0, j0 + 1.0));
        (1.0 - fv) * ((1.0 - fu) * h00 + fu * h10) + fv * ((1.0 - fu) * h01 + fu * h11)
    }

    fn max_height(&self) -> f64 {
        self.max
    }

    fn period(&self) -> f64 {
        self.spacing * self.nx as f64
    }

    fn feature(&self) -> f64 {
        self.spacing
    }
}

/// A plate law between a sphere of radius `a` and a rough wall.
pub struct RoughPlate<'s> {
    law: PlateLaw,
    smooth: SurfaceElement,
    surface: &'s dyn Surface,
    closest_approach: f64,
    disc: Disc,
}

/// The square grid of surface elements over the part of a sphere's projected disc where
/// a textured wall can matter (r ≤ reach), at a spacing that resolves the texture.
#[derive(Clone, Copy, Debug)]
pub struct Disc {
    a: f64,
    /// Spacing of the grid, m, and its half-width in elements.
    step: f64,
    half: i64,
}

impl Disc {
    /// The disc of a sphere of radius `a` (m) over r ≤ `reach` (m), with [`PER_FEATURE`]
    /// elements per `feature` (m) and at most [`MAX_ACROSS`] across.
    pub fn new(a: f64, reach: f64, feature: f64) -> Self {
        let step = (feature / PER_FEATURE).max(2.0 * reach / MAX_ACROSS);
        Self {
            a,
            step,
            half: (reach / step).ceil() as i64,
        }
    }

    /// The reach of a law of `range` (m) over a texture `height` (m) high: the disc where
    /// the local gap is within range of the closest one, √(2a (range + height)) ≤ a.
    pub fn reach(a: f64, range: f64, height: f64) -> f64 {
        (2.0 * a * (range + height)).sqrt().min(a)
    }

    /// Area of one element, m².
    pub fn element_area(&self) -> f64 {
        self.step * self.step
    }

    /// The elements: their offsets (x, y) from the axis (m) and the sphere's height there
    /// above its lowest point, a − √(a² − r²) (m, written without cancellation).
    pub fn elements(&self) -> impl Iterator<Item = (f64, f64, f64)> + '_ {
        let (a, h) = (self.a, self.step);
        let reach2 = (self.half as f64 * h).powi(2);
        (-self.half..=self.half).flat_map(move |j| {
            (-self.half..=self.half).filter_map(move |i| {
                let (x, y) = (i as f64 * h, j as f64 * h);
                let r2 = x * x + y * y;
                (r2 <= reach2).then(|| (x, y, r2 / (a + (a * a - r2).max(0.0).sqrt())))
            })
        })
    }
}

/// A wall a sphere's interaction depends on the placement over: rough ([`RoughPlate`])
/// or charge-patchy ([`super::patchy::PatchyPlate`]).
pub trait TexturedPlate: Sync {
    /// The separation from the base plane (m) at which the sphere, its axis over
    /// (x₀, y₀), first touches the wall.
    fn touch(&self, xy: (f64, f64)) -> f64;
    /// Energy (J) and force (N, positive repels) at separation `d` (m, from the base
    /// plane) with the sphere's axis over (x₀, y₀) (m).
    fn at(&self, d: f64, xy: (f64, f64)) -> (f64, f64);
}

/// Elements per smallest feature of the surface across the integration grid.
const PER_FEATURE: f64 = 6.0;
/// Largest number of elements across the disc's diameter.
const MAX_ACROSS: f64 = 600.0;

impl<'s> RoughPlate<'s> {
    /// The law `law` (its range `range`, m: where it has fallen to a negligible part)
    /// between a sphere of radius `a` (> 0 m) and `surface`, with local gaps held at
    /// `closest_approach` (> 0 m).
    pub fn new(
        law: PlateLaw,
        range: f64,
        a: f64,
        surface: &'s dyn Surface,
        closest_approach: f64,
    ) -> Result<Self> {
        let a = Check::new("radius", "m", a).positive()?;
        let d0 = Check::new("closest approach", "m", closest_approach).positive()?;
        let range = Check::new("range", "m", range).positive()?;
        let smooth = SurfaceElement::new(law, PairGeometry::SpherePlate { a })?;
        let reach = Disc::reach(a, range, surface.max_height());
        Ok(Self {
            law,
            smooth,
            surface,
            closest_approach: d0,
            disc: Disc::new(a, reach, surface.feature()),
        })
    }

    /// The separation from the base plane (m) at which the sphere, its axis over
    /// (x₀, y₀), first touches the wall: the largest η − (a − √(a² − r²)) over the disc
    /// (0 over a flat wall; above it under a protrusion, below it over a pit).
    pub fn touch(&self, (x0, y0): (f64, f64)) -> f64 {
        self.disc
            .elements()
            .map(|(x, y, rise)| self.surface.height(x0 + x, y0 + y) - rise)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Energy (J) and force (N, positive repels) at separation `d` (m, from the base
    /// plane) with the sphere's axis over (x₀, y₀) (m).
    pub fn at(&self, d: f64, (x0, y0): (f64, f64)) -> (f64, f64) {
        let (mut du, mut df) = (0.0, 0.0);
        for (x, y, rise) in self.disc.elements() {
            let eta = self.surface.height(x0 + x, y0 + y);
            if eta == 0.0 {
                continue;
            }
            let smooth = d + rise;
            let g = (smooth - eta).max(self.closest_approach);
            let s = smooth.max(self.closest_approach);
            du += self.law.energy(g) - self.law.energy(s);
            df += self.law.pressure(g) - self.law.pressure(s);
        }
        let area = self.disc.element_area();
        let base = d.max(self.closest_approach);
        (
            self.smooth.energy(base) + du * area,
            self.smooth.force(base) + df * area,
        )
    }
}

impl TexturedPlate for RoughPlate<'_> {
    fn touch(&self, xy: (f64, f64)) -> f64 {
        RoughPlate::touch(self, xy)
    }
    fn at(&self, d: f64, xy: (f64, f64)) -> (f64, f64) {
        RoughPlate::at(self, d, xy)
    }
}

/// Sphere positions over a surface of `period` (m): `count` of them, seeded (the same
/// seed gives the same placements).
pub fn placements(period: f64, count: usize, seed: u64) -> Vec<(f64, f64)> {
    let mut rng = Pcg64::seed_from_u64(seed ^ 0x5eed_0f51_ace5);
    (0..count)
        .map(|_| (rng.random::<f64>() * period, rng.random::<f64>() * period))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: f64 = 2.1e-6;

    fn edl() -> PlateLaw {
        PlateLaw::Exponential {
            amplitude: 1e-3,
            kappa: 1.0 / 3e-9,
        }
    }

    /// A flat map is the smooth wall; a map raised everywhere by c is the smooth wall
    /// c nearer (to the grid's resolution of the disc, 1e-3); seen failing with the
    /// wall's height added to the gap instead of subtracted.
    #[test]
    fn flat_and_raised_maps_are_the_smooth_wall() {
        let flat = HeightMap::new(10e-9, 4, vec![0.0; 16]).unwrap();
        let smooth = SurfaceElement::new(edl(), PairGeometry::SpherePlate { a: A }).unwrap();
        let p = RoughPlate::new(edl(), 30e-9, A, &flat, 0.2e-9).unwrap();
        let (u, f) = p.at(2e-9, (0.0, 0.0));
        assert_eq!(u, smooth.energy(2e-9));
        assert_eq!(f, smooth.force(2e-9));
        // a map whose mean is removed: one raised cell of 16 is the one asperity-like
        // feature; instead raise a full-period plateau by building the map offset
        struct Raised(f64);
        impl Surface for Raised {
            fn height(&self, _x: f64, _y: f64) -> f64 {
                self.0
            }
            fn max_height(&self) -> f64 {
                self.0
            }
            fn period(&self) -> f64 {
                1e-6
            }
            fn feature(&self) -> f64 {
                5e-9
            }
        }
        let raised = Raised(1e-9);
        let p = RoughPlate::new(edl(), 30e-9, A, &raised, 0.2e-9).unwrap();
        let (u, _) = p.at(3e-9, (0.0, 0.0));
        let want = smooth.energy(2e-9);
        assert!(((u - want) / want).abs() < 1e-3, "{u:e} vs {want:e}");
    }

    /// Protrusions under a sphere raise a repulsive barrier's reach and their mean over
    /// placements lies between the lowest and highest placement; depressions lower it;
    /// the same seed gives the same surface.
    #[test]
    fn asperities_spread_the_interaction_over_placements() {
        let bumps = Asperities::new(20e-9, 2e13, true, Placement::Random { seed: 4 }).unwrap();
        let again = Asperities::new(20e-9, 2e13, true, Placement::Random { seed: 4 }).unwrap();
        let pits = Asperities::new(20e-9, 2e13, false, Placement::Random { seed: 4 }).unwrap();
        let smooth = SurfaceElement::new(edl(), PairGeometry::SpherePlate { a: A }).unwrap();
        let d = 25e-9;
        let at = |s: &dyn Surface| {
            let p = RoughPlate::new(edl(), 30e-9, A, s, 0.2e-9).unwrap();
            placements(s.period(), 24, 1)
                .into_iter()
                .map(|xy| p.at(d, xy).0)
                .collect::<Vec<_>>()
        };
        let (b, b2, q) = (at(&bumps), at(&again), at(&pits));
        assert_eq!(b, b2);
        let base = smooth.energy(d);
        let (lo, hi) = b
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(l, h), &u| (l.min(u), h.max(u)));
        assert!(
            lo >= base * (1.0 - 1e-12),
            "a protrusion never lowers a repulsion"
        );
        assert!(
            hi > 1.05 * base,
            "no placement feels its asperities: {hi:e} vs {base:e}"
        );
        assert!(q.iter().all(|&u| u <= base * (1.0 + 1e-12)));
        assert!(q.iter().any(|&u| u < 0.99 * base));
    }

    #[test]
    fn bad_surfaces_are_refused() {
        assert!(Asperities::new(20e-9, 1e16, true, Placement::Lattice).is_err());
        assert!(Asperities::new(-1.0, 1e12, true, Placement::Lattice).is_err());
        assert!(HeightMap::new(1e-9, 3, vec![0.0; 8]).is_err());
        assert!(HeightMap::new(1e-9, 2, vec![0.0, f64::NAN, 0.0, 0.0]).is_err());
    }
}
