//! The structured Cartesian grid of the fluid (SPEC §5): uniform cells, independent of
//! the particle size, periodic or bounded along each axis. Cell-centred fields are flat
//! arrays in C order, index (i·ny + j)·nz + k, like a numpy array of shape (nx, ny, nz).

use colloidem_core::Vec3;
use colloidem_core::error::{Check, Error, Result};
use serde::{Deserialize, Serialize};

/// A cell field of `len` values for a grid of `cells` cells, or an error naming `what`.
pub(crate) fn check_cells(cells: usize, len: usize, what: &str) -> Result<()> {
    if len == cells {
        Ok(())
    } else {
        Err(Error::Invalid {
            parameter: what.into(),
            reason: format!("{len} values for a grid of {cells} cells"),
        })
    }
}

/// A uniform Cartesian grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    /// Lower corner, m.
    pub lo: Vec3,
    /// Upper corner, m.
    pub hi: Vec3,
    /// Cells per axis.
    pub cells: [usize; 3],
    /// Periodic axes.
    pub periodic: [bool; 3],
}

impl Grid {
    /// A checked grid: hi > lo, at least one cell per axis.
    pub fn new(lo: Vec3, hi: Vec3, cells: [usize; 3], periodic: [bool; 3]) -> Result<Self> {
        for k in 0..3 {
            Check::new("grid.lo", "m", lo[k]).finite()?;
            Check::new("grid.hi - grid.lo", "m", hi[k] - lo[k]).positive()?;
            if cells[k] == 0 {
                return Err(Error::Invalid {
                    parameter: "grid.cells".into(),
                    reason: format!("axis {k} has no cells; at least 1 is needed"),
                });
            }
        }
        let grid = Self {
            lo,
            hi,
            cells,
            periodic,
        };
        grid.check_size()?;
        Ok(grid)
    }

    /// Refuses a grid whose solver would not fit into the available memory: the
    /// solver's fields, multigrid levels and the coupling's take about 60 f64 per cell.
    pub fn check_size(&self) -> Result<()> {
        let total = self.cells.iter().map(|&c| c as f64).product::<f64>();
        colloidem_core::memory::check("grid.cells", total, 60.0 * 8.0)
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.cells.iter().product()
    }

    /// Whether the grid has no cells (never true for a checked grid).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Cell edge lengths, m.
    pub fn spacing(&self) -> Vec3 {
        let l = self.hi - self.lo;
        Vec3::new(
            l[0] / self.cells[0] as f64,
            l[1] / self.cells[1] as f64,
            l[2] / self.cells[2] as f64,
        )
    }

    /// Cell volume, m³.
    pub fn cell_volume(&self) -> f64 {
        let h = self.spacing();
        h[0] * h[1] * h[2]
    }

    /// Flat index of cell (i, j, k).
    #[inline]
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        (i * self.cells[1] + j) * self.cells[2] + k
    }

    /// Cell (i, j, k) of a flat index.
    #[inline]
    pub fn ijk(&self, index: usize) -> [usize; 3] {
        let k = index % self.cells[2];
        let j = (index / self.cells[2]) % self.cells[1];
        let i = index / (self.cells[1] * self.cells[2]);
        [i, j, k]
    }

    /// Centre of cell (i, j, k), m.
    pub fn centre(&self, i: usize, j: usize, k: usize) -> Vec3 {
        let h = self.spacing();
        self.lo
            + Vec3::new(
                (i as f64 + 0.5) * h[0],
                (j as f64 + 0.5) * h[1],
                (k as f64 + 0.5) * h[2],
            )
    }

    /// The cell holding `x` (periodic axes wrapped; None outside a bounded axis).
    pub fn cell_of(&self, x: &Vec3) -> Option<[usize; 3]> {
        let h = self.spacing();
        let mut c = [0usize; 3];
        for a in 0..3 {
            let mut u = ((x[a] - self.lo[a]) / h[a]).floor() as i64;
            let n = self.cells[a] as i64;
            if self.periodic[a] {
                u = u.rem_euclid(n);
            } else if u < 0 || u >= n {
                // a point exactly on the upper face belongs to the last cell
                if u == n && x[a] <= self.hi[a] {
                    u = n - 1;
                } else {
                    return None;
                }
            }
            c[a] = u as usize;
        }
        Some(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_round_trip_and_centres() {
        let g = Grid::new(
            Vec3::zeros(),
            Vec3::new(3.0, 4.0, 5.0),
            [3, 4, 5],
            [false; 3],
        )
        .unwrap();
        assert_eq!(g.len(), 60);
        for n in 0..g.len() {
            let [i, j, k] = g.ijk(n);
            assert_eq!(g.index(i, j, k), n);
        }
        assert_eq!(g.centre(2, 3, 4), Vec3::new(2.5, 3.5, 4.5));
        assert_eq!(g.cell_volume(), 1.0);
    }

    #[test]
    fn cell_lookup_with_periodic_wrap() {
        let g = Grid::new(
            Vec3::zeros(),
            Vec3::new(1.0, 1.0, 1.0),
            [4, 4, 4],
            [true, false, false],
        )
        .unwrap();
        assert_eq!(g.cell_of(&Vec3::new(-0.1, 0.3, 0.99)), Some([3, 1, 3]));
        assert_eq!(g.cell_of(&Vec3::new(0.5, 1.0, 0.5)), Some([2, 3, 2]));
        assert_eq!(g.cell_of(&Vec3::new(0.5, 1.2, 0.5)), None);
    }

    #[test]
    fn empty_axis_refused() {
        assert!(
            Grid::new(
                Vec3::zeros(),
                Vec3::new(1.0, 1.0, 1.0),
                [0, 1, 1],
                [false; 3]
            )
            .is_err()
        );
        assert!(
            Grid::new(
                Vec3::zeros(),
                Vec3::new(1.0, 0.0, 1.0),
                [1, 1, 1],
                [false; 3]
            )
            .is_err()
        );
    }
}
