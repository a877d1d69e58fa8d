//! The flow axis and the Darcy sink of the porous zones.
//!
//! A zone of total resistance R over its thickness along the flow axis gives each fluid
//! cell β = ν R / thickness in proportion to the volume it shares with the zone, so that
//! ∫β dx = ν R across the zone exactly; solid cells get none.

use colloidem_core::error::{Error, Result};

use super::AXES;
use super::config::{Boundary, FluidConfig};
use super::layout::Layout;

/// The axis the flow is driven along: that of the first pressure outlet, else of the
/// first condition, else the largest component of the body force (none: no driving).
pub(super) fn flow_axis(config: &FluidConfig) -> Option<usize> {
    config
        .boundaries
        .iter()
        .find(|b| matches!(b, Boundary::PressureOutlet { .. }))
        .or(config.boundaries.first())
        .map(|b| b.face().axis())
        .or_else(|| {
            let f = config.body_force;
            (f.norm() > 0.0).then(|| f.iamax())
        })
}

/// The Darcy coefficient β (1/s) of every cell (C order) from `config.porous`, each zone
/// resolved along `flow_axis` (none: its thinnest clipped extent). Refuses a zone that
/// leaves the domain along that axis or shares no volume with the fluid cells.
pub(super) fn darcy_sink(
    config: &FluidConfig,
    lay: &Layout,
    nu: f64,
    solid: &[bool],
    flow_axis: Option<usize>,
) -> Result<Vec<f64>> {
    let g = &config.grid;
    let mut darcy = vec![0.0; lay.ncell];
    for (zi, z) in config.porous.iter().enumerate() {
        let clipped = [0, 1, 2].map(|a| z.hi[a].min(g.hi[a]) - z.lo[a].max(g.lo[a]));
        let ax = flow_axis.unwrap_or_else(|| {
            (0..3)
                .min_by(|&x, &y| clipped[x].total_cmp(&clipped[y]))
                .unwrap_or(0)
        });
        let ext = g.hi[ax] - g.lo[ax];
        if z.lo[ax] < g.lo[ax] - 1e-9 * ext || z.hi[ax] > g.hi[ax] + 1e-9 * ext {
            return Err(Error::Invalid {
                parameter: format!("porous[{zi}]"),
                reason: format!(
                    "the zone [{:e}, {:e}] m along the flow axis {} must lie inside the domain [{:e}, {:e}] m",
                    z.lo[ax], z.hi[ax], AXES[ax], g.lo[ax], g.hi[ax]
                ),
            });
        }
        let beta = nu * z.resistance / (z.hi[ax] - z.lo[ax]);
        let mut shared = 0.0;
        for (c, d) in darcy.iter_mut().enumerate() {
            let cc = lay.cell_coords(c);
            let mut frac = 1.0;
            for a in 0..3 {
                let clo = g.lo[a] + cc[a] as f64 * lay.h[a];
                let o = (z.hi[a].min(clo + lay.h[a]) - z.lo[a].max(clo)).max(0.0);
                frac *= o / lay.h[a];
            }
            if frac > 0.0 && !solid[c] {
                *d += frac * beta;
                shared += frac;
            }
        }
        if shared == 0.0 {
            return Err(Error::Invalid {
                parameter: format!("porous[{zi}]"),
                reason: "the zone shares no volume with the fluid cells of the domain".into(),
            });
        }
    }
    Ok(darcy)
}
