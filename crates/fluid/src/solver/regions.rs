//! The connected fluid regions: inlets that reach no outlet are refused, and regions
//! without any pressure condition ("floating") are labelled for the pressure solve.
//!
//! Regions are the components of fluid cells joined by unknown faces
//! ([`super::layout::components`]). Every velocity inlet must have fluid cells and
//! share a region with a pressure outlet; a floating region's pressure is defined only
//! up to a constant, which [`Floating`] projects out.

use colloidem_core::error::{Error, Result};
use colloidem_core::walls::Wall;

use super::cg::Floating;
use super::config::Boundary;
use super::layout::{Layout, components};
use super::{AXES, InletFace, PressureFace};

/// The floating pressure regions of the fluid cells (numbered in cell order), after
/// checking that every velocity inlet has fluid cells (else "completely blocked", naming
/// the walls on its face) and reaches a pressure outlet (else the cross-section that
/// closes it and the walls in it).
pub(super) fn pressure_regions(
    lay: &Layout,
    boundaries: &[Boundary],
    walls: &[Wall],
    solid: &[bool],
    unknown: &[Vec<bool>; 3],
    inlets: &[InletFace],
    pfaces: &[PressureFace],
) -> Result<Floating> {
    let (label, ncomp) = components(lay, solid, unknown);
    let mut comp_pressure = vec![false; ncomp];
    let mut comp_outlet = vec![false; ncomp];
    for pf in pfaces {
        let l = label[pf.cell] as usize;
        comp_pressure[l] = true;
        if matches!(boundaries[pf.bc], Boundary::PressureOutlet { .. }) {
            comp_outlet[l] = true;
        }
    }
    for (i, b) in boundaries.iter().enumerate() {
        if !b.is_inlet() {
            continue;
        }
        let cells: Vec<usize> = inlets
            .iter()
            .filter(|x| x.bc == i)
            .map(|x| x.cell)
            .chain(pfaces.iter().filter(|x| x.bc == i).map(|x| x.cell))
            .collect();
        let face = b.face();
        if cells.is_empty() {
            let names = walls_in_layer(
                lay,
                walls,
                face.axis(),
                if face.upper() {
                    lay.n[face.axis()] - 1
                } else {
                    0
                },
            );
            return Err(Error::Invalid {
                parameter: format!("boundaries[{i}] ({} on {face})", b.kind()),
                reason: format!(
                    "the inlet is completely blocked: every cell on face {face} (the layer {} ∈ [{:e}, {:e}] m) is \
                     solid{}",
                    AXES[face.axis()],
                    layer_lo(
                        lay,
                        face.axis(),
                        if face.upper() {
                            lay.n[face.axis()] - 1
                        } else {
                            0
                        }
                    ),
                    layer_lo(
                        lay,
                        face.axis(),
                        if face.upper() { lay.n[face.axis()] } else { 1 }
                    ),
                    names
                ),
            });
        }
        for &c in &cells {
            let l = label[c] as usize;
            if comp_outlet[l] {
                continue;
            }
            let a = face.axis();
            let layers = (0..lay.ncell)
                .filter(|&x| label[x] as usize == l)
                .map(|x| lay.cell_coords(x)[a]);
            let (reach, blocked) = if face.upper() {
                let m = layers.min().unwrap_or(0);
                (m, m.checked_sub(1))
            } else {
                let m = layers.max().unwrap_or(0);
                (m, if m + 1 < lay.n[a] { Some(m + 1) } else { None })
            };
            let reason = match blocked {
                Some(bl) => format!(
                    "the inlet is blocked: the fluid connected to it ends at layer {}={reach} and the \
                     cross-section {} ∈ [{:e}, {:e}] m is closed by solid cells{}; no outlet can be reached",
                    ["i", "j", "k"][a],
                    AXES[a],
                    layer_lo(lay, a, bl),
                    layer_lo(lay, a, bl + 1),
                    walls_in_layer(lay, walls, a, bl)
                ),
                None => "the fluid connected to the inlet reaches no pressure outlet (the outlet faces are \
                         covered by solid cells or lie in another, disconnected region)"
                    .to_string(),
            };
            return Err(Error::Invalid {
                parameter: format!("boundaries[{i}] ({} on {face})", b.kind()),
                reason,
            });
        }
    }
    let mut flabel = vec![u32::MAX; lay.ncell];
    let mut fmap = vec![u32::MAX; ncomp];
    let mut nfloat = 0u32;
    for c in 0..lay.ncell {
        if solid[c] {
            continue;
        }
        let l = label[c] as usize;
        if !comp_pressure[l] {
            if fmap[l] == u32::MAX {
                fmap[l] = nfloat;
                nfloat += 1;
            }
            flabel[c] = fmap[l];
        }
    }
    Ok(Floating::new(flabel, nfloat as usize))
}

/// Lower coordinate of layer `layer` along axis a.
fn layer_lo(lay: &Layout, a: usize, layer: usize) -> f64 {
    lay.lo[a] + layer as f64 * lay.h[a]
}

/// " (walls 'a', 'b')" naming the walls that hold cell centres of layer `layer` along a.
fn walls_in_layer(lay: &Layout, walls: &[Wall], a: usize, layer: usize) -> String {
    let mut names: Vec<&str> = Vec::new();
    for c in 0..lay.ncell {
        let cc = lay.cell_coords(c);
        if cc[a] != layer {
            continue;
        }
        let x = lay.centre(cc);
        for w in walls {
            if !names.contains(&w.name.as_str()) && w.contains(&x) {
                names.push(&w.name);
            }
        }
    }
    if names.is_empty() {
        String::new()
    } else {
        format!(
            " (inside wall(s) {})",
            names
                .iter()
                .map(|n| format!("'{n}'"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
}
