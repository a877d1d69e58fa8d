//! The solid mask of the grid: which cells are inside a wall.
//!
//! A cell is solid exactly when its centre is inside any of the walls; the mask is
//! fixed for the solver's lifetime and every other part of the setup (face
//! classification, pressure regions, porous zones, operators) is built from it.

use colloidem_core::walls::Wall;
use rayon::prelude::*;

use super::layout::Layout;

/// The solid mask, one flag per cell in C order: `true` when the cell centre lies
/// inside any of `walls` (none: all fluid).
pub(super) fn solid_cells(lay: &Layout, walls: &[Wall]) -> Vec<bool> {
    let mut solid = vec![false; lay.ncell];
    solid
        .par_iter_mut()
        .enumerate()
        .with_min_len(1024)
        .for_each(|(c, s)| {
            let x = lay.centre(lay.cell_coords(c));
            *s = walls.iter().any(|w| w.contains(&x));
        });
    solid
}
