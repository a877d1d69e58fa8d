//! Charge-heterogeneous walls: discs of a second surface potential ψ_p (patches of radius
//! r_p covering an area fraction f) on a wall of potential ψ_w, by surface element
//! integration over the sphere's disc (the grid-surface integration of Duffadar & Davis,
//! J. Colloid Interface Sci. 308, 2007): each element faces either the wall or a patch,
//!
//!   U(D) = U_w(D) + Σ_{elements over a patch} [E_p(g) − E_w(g)] ΔA,  g = D + a − √(a² − r²),
//!
//! U_w the closed sphere–plate SEI form of the uniform wall ([`super::sei`]), E_w and E_p
//! the double layer's plate–plate energies with the wall's and the patch's potentials
//! (linear superposition, so E is linear in the wall's reduced potential); the other
//! families do not depend on the charge and stay smooth. Local gaps below the closest
//! approach are held there. The sum runs over r ≤ √(2a ℓ), ℓ the law's range.
//!
//! Invariants: a patch of the wall's own potential, or no patch under the disc, gives the
//! uniform wall; averaged over random placements of the sphere the energy is
//! U_w + f (U_p − U_w) over the disc, the area-weighted mean of the two uniform walls.

use super::rough::{Asperities, Disc, Placement, Surface, TexturedPlate};
use super::sei::{PlateLaw, SurfaceElement};
use super::{PairGeometry, SurfaceForce};
use crate::error::{Check, Error, Result};

/// Disc-shaped patches on a periodic square patch of the wall.
#[derive(Clone, Debug)]
pub struct Patches {
    /// The discs, as unit-height asperities of their radius: inside where the height is > 0.
    discs: Asperities,
    fraction: f64,
}

impl Patches {
    /// Patches of `radius` r_p (> 0 m) covering the area `fraction` f of the wall, placed
    /// at random (seeded; overlapping, at the density −ln(1 − f)/(π r_p²) whose coverage
    /// is f; f < 0.95) or on a square lattice (density f/(π r_p²); f ≤ π/4, the discs
    /// touching).
    pub fn new(radius: f64, fraction: f64, placement: Placement) -> Result<Self> {
        let r = Check::new("patch radius", "m", radius).positive()?;
        let (density, largest) = match placement {
            Placement::Random { .. } => (
                -(1.0 - fraction).ln() / (std::f64::consts::PI * r * r),
                0.95,
            ),
            Placement::Lattice => (
                fraction / (std::f64::consts::PI * r * r),
                std::f64::consts::FRAC_PI_4,
            ),
        };
        if !(fraction > 0.0 && fraction <= largest) {
            return Err(Error::OutOfRange {
                parameter: "patch fraction".into(),
                unit: "1",
                value: fraction,
                valid: format!("> 0 and ≤ {largest:.3} for this placement"),
            });
        }
        Ok(Self {
            discs: Asperities::new(r, density, true, placement)?,
            fraction,
        })
    }

    /// Whether (x, y) (m) lies on a patch.
    pub fn covers(&self, x: f64, y: f64) -> bool {
        self.discs.height(x, y) > 0.0
    }

    /// The nominal area fraction.
    pub fn fraction(&self) -> f64 {
        self.fraction
    }

    /// The area fraction this pattern covers (a random pattern's differs from the
    /// nominal one by its finite number of discs), on a grid of 8 points per patch
    /// radius (at least 256 per period).
    pub fn coverage(&self) -> f64 {
        let period = self.period();
        let n = ((8.0 * period / self.discs.feature()).ceil() as usize).max(256);
        let h = period / n as f64;
        let covered = (0..n * n)
            .filter(|&k| self.covers(((k % n) as f64 + 0.5) * h, ((k / n) as f64 + 0.5) * h))
            .count();
        covered as f64 / (n * n) as f64
    }

    /// Period of the pattern in x and y, m.
    pub fn period(&self) -> f64 {
        self.discs.period()
    }
}

/// The double layer of a sphere of radius `a` against a wall with [`Patches`].
pub struct PatchyPlate<'p> {
    wall: PlateLaw,
    patch: PlateLaw,
    smooth: SurfaceElement,
    patches: &'p Patches,
    closest_approach: f64,
    disc: Disc,
}

impl<'p> PatchyPlate<'p> {
    /// The wall's law `wall` and the patches' law `patch` (plate–plate, of range `range`
    /// m) between a sphere of radius `a` (> 0 m) and the wall, local gaps held at
    /// `closest_approach` (> 0 m).
    pub fn new(
        wall: PlateLaw,
        patch: PlateLaw,
        range: f64,
        a: f64,
        patches: &'p Patches,
        closest_approach: f64,
    ) -> Result<Self> {
        let a = Check::new("radius", "m", a).positive()?;
        let d0 = Check::new("closest approach", "m", closest_approach).positive()?;
        let range = Check::new("range", "m", range).positive()?;
        let reach = Disc::reach(a, range, 0.0);
        Ok(Self {
            wall,
            patch,
            smooth: SurfaceElement::new(wall, PairGeometry::SpherePlate { a })?,
            patches,
            closest_approach: d0,
            disc: Disc::new(a, reach, patches.discs.feature()),
        })
    }
}

impl TexturedPlate for PatchyPlate<'_> {
    /// The wall is flat: the sphere touches at its base plane.
    fn touch(&self, _xy: (f64, f64)) -> f64 {
        0.0
    }

    fn at(&self, d: f64, (x0, y0): (f64, f64)) -> (f64, f64) {
        let (mut du, mut df) = (0.0, 0.0);
        for (x, y, rise) in self.disc.elements() {
            if self.patches.covers(x0 + x, y0 + y) {
                let g = (d + rise).max(self.closest_approach);
                du += self.patch.energy(g) - self.wall.energy(g);
                df += self.patch.pressure(g) - self.wall.pressure(g);
            }
        }
        let area = self.disc.element_area();
        let base = d.max(self.closest_approach);
        (
            self.smooth.energy(base) + du * area,
            self.smooth.force(base) + df * area,
        )
    }
}

/// A family that does not see the texture: the smooth sphere–plate SEI form.
pub struct FlatPlate {
    smooth: SurfaceElement,
    closest_approach: f64,
}

impl FlatPlate {
    /// The law `law` between a sphere of radius `a` (> 0 m) and a flat wall.
    pub fn new(law: PlateLaw, a: f64, closest_approach: f64) -> Result<Self> {
        let a = Check::new("radius", "m", a).positive()?;
        Ok(Self {
            smooth: SurfaceElement::new(law, PairGeometry::SpherePlate { a })?,
            closest_approach: Check::new("closest approach", "m", closest_approach).positive()?,
        })
    }
}

impl TexturedPlate for FlatPlate {
    fn touch(&self, _xy: (f64, f64)) -> f64 {
        0.0
    }

    fn at(&self, d: f64, _xy: (f64, f64)) -> (f64, f64) {
        let base = d.max(self.closest_approach);
        (self.smooth.energy(base), self.smooth.force(base))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::colloid::rough::placements;

    const A: f64 = 2.1e-6;
    const D0: f64 = 0.158e-9;

    /// A double layer of plate amplitude `c` (J/m², the product of the two reduced
    /// potentials' factor) at 100 mM (κ⁻¹ ≈ 0.96 nm).
    fn edl(c: f64) -> PlateLaw {
        PlateLaw::Exponential {
            amplitude: c,
            kappa: 1.0 / 0.96e-9,
        }
    }

    /// A patch of the wall's own potential is the uniform wall, at every placement, to
    /// round-off.
    #[test]
    fn patches_of_the_walls_potential_are_the_uniform_wall() {
        let patches = Patches::new(20e-9, 0.3, Placement::Random { seed: 3 }).unwrap();
        let plate = PatchyPlate::new(edl(1e-3), edl(1e-3), 10e-9, A, &patches, D0).unwrap();
        let smooth = SurfaceElement::new(edl(1e-3), PairGeometry::SpherePlate { a: A }).unwrap();
        for xy in placements(patches.period(), 5, 1) {
            for d in [0.3e-9, 1e-9, 3e-9] {
                let (u, f) = plate.at(d, xy);
                assert_eq!((u, f), (smooth.energy(d), smooth.force(d)));
            }
        }
    }

    /// Averaged over random placements, the energy is the area-weighted mean of the two
    /// uniform walls, U_w + f (U_p − U_w) with f the pattern's coverage, within three
    /// standard errors of the placements'
    /// mean (the disc holds ~ 30 patches, so each placement scatters by ~ 1/√30 of the
    /// patch term). Checked to fail with the two laws swapped in the element sum (the
    /// mean then moves by 2f (U_p − U_w): 11 standard errors at 0.5 nm).
    #[test]
    fn the_mean_over_placements_is_the_area_weighted_mean() {
        let f = 0.25;
        let patches = Patches::new(15e-9, f, Placement::Random { seed: 11 }).unwrap();
        let (cw, cp) = (1.2e-3, -0.8e-3); // a repulsive wall with attractive patches
        let plate = PatchyPlate::new(edl(cw), edl(cp), 10e-9, A, &patches, D0).unwrap();
        let uniform = |c: f64, d: f64| {
            SurfaceElement::new(edl(c), PairGeometry::SpherePlate { a: A })
                .unwrap()
                .energy(d)
        };
        let spots = placements(patches.period(), 64, 2);
        let f = patches.coverage();
        assert!((f - 0.25).abs() < 0.1, "coverage {f}");
        for d in [0.5e-9, 1.5e-9] {
            let us: Vec<f64> = spots.iter().map(|&xy| plate.at(d, xy).0).collect();
            let n = us.len() as f64;
            let mean = us.iter().sum::<f64>() / n;
            let sd = (us.iter().map(|u| (u - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
            let expected = uniform(cw, d) + f * (uniform(cp, d) - uniform(cw, d));
            assert!(sd > 0.0, "the placements differ");
            assert!(
                (mean - expected).abs() < 3.0 * sd / n.sqrt(),
                "D = {d:e}: mean {mean:e} vs {expected:e} (sd {sd:e})"
            );
        }
    }

    /// Bad patches are refused, naming the parameter.
    #[test]
    fn bad_patches_are_refused() {
        let e = Patches::new(20e-9, 0.99, Placement::Random { seed: 0 }).unwrap_err();
        assert!(e.to_string().contains("patch fraction"), "{e}");
        let e = Patches::new(20e-9, 0.9, Placement::Lattice).unwrap_err();
        assert!(e.to_string().contains("patch fraction"), "{e}");
        let e = Patches::new(-1.0, 0.2, Placement::Lattice).unwrap_err();
        assert!(e.to_string().contains("patch radius"), "{e}");
    }
}
