//! Classification of the staggered faces: unknown (solved for), velocity-inlet and
//! pressure faces.
//!
//! An interior face is unknown when both its cells are fluid; a domain face is unknown
//! only on a pressure condition of a fluid cell. Velocity-inlet faces of fluid cells
//! are fixed and listed for their boundary values; faces of solid cells, no-slip walls
//! and periodic images are fixed at zero. Both lists are in face order, axis by axis.

use super::config::{Boundary, Face};
use super::layout::{FaceBc, Layout};
use super::{InletFace, PressureFace};

/// The faces of the grid sorted by their role.
pub(super) struct FaceClasses {
    /// Per axis, per face: solved for.
    pub(super) unknown: [Vec<bool>; 3],
    /// The velocity-inlet faces of fluid cells.
    pub(super) inlets: Vec<InletFace>,
    /// The pressure-condition faces of fluid cells (also unknown).
    pub(super) pfaces: Vec<PressureFace>,
}

/// Classifies every face of `lay` against the solid mask `solid` and the domain
/// conditions `boundaries` (indexed by the layout's `bc`).
pub(super) fn classify_faces(lay: &Layout, boundaries: &[Boundary], solid: &[bool]) -> FaceClasses {
    let mut unknown: [Vec<bool>; 3] = [0, 1, 2].map(|a| vec![false; lay.nface(a)]);
    let mut inlets = Vec::new();
    let mut pfaces = Vec::new();
    for (a, unk) in unknown.iter_mut().enumerate() {
        for (f, uf) in unk.iter_mut().enumerate() {
            let q = lay.face_coords(a, f);
            match lay.face_cells(a, q) {
                (Some(l), Some(h)) => *uf = !solid[l] && !solid[h],
                (lo, hi) => {
                    let upper = hi.is_none();
                    let cell = lo.or(hi).expect("a face has at least one cell");
                    let face = Face::new(a, upper);
                    if let FaceBc::Bc(i) = lay.bc[face.index()] {
                        if solid[cell] {
                            continue;
                        }
                        if boundaries[i].is_pressure() {
                            *uf = true;
                            let outward = if upper { 1.0 } else { -1.0 };
                            pfaces.push(PressureFace {
                                axis: a,
                                face: f,
                                cell,
                                bc: i,
                                outward,
                            });
                        } else {
                            inlets.push(InletFace {
                                axis: a,
                                face: f,
                                cell,
                                bc: i,
                                sign: face.inward(),
                            });
                        }
                    }
                }
            }
        }
    }
    FaceClasses {
        unknown,
        inlets,
        pfaces,
    }
}
