//! The XDMF sidecar (`<file>.xdmf`) of a run file: a temporal collection of the particle
//! frames (points and every per-particle dataset) and of the fluid frames, rewritten
//! whole with every frame so that ParaView always sees the frames written so far.
//!
//! A frame without particles is an empty grid: the XDMF readers refuse data items of
//! zero rows.

use std::fmt::Write as _;

use super::{Frame, RunWriter};
use crate::error::{Error, Result};

/// How the XDMF sidecar lists a per-particle dataset: name, XDMF attribute type,
/// components per particle, XDMF number type and precision (bytes).
pub type XdmfField = (&'static str, &'static str, usize, &'static str, u8);

/// The per-particle datasets of every frame besides `position` (the geometry), as the
/// XDMF sidecar lists them.
pub const PARTICLE_FIELDS: [XdmfField; 6] = [
    ("id", "Scalar", 1, "UInt", 8),
    ("species", "Scalar", 1, "UInt", 2),
    ("radius", "Scalar", 1, "Float", 8),
    ("velocity", "Vector", 3, "Float", 8),
    ("omega", "Vector", 3, "Float", 8),
    ("coordination", "Scalar", 1, "UInt", 4),
];

/// The per-particle datasets [`RunWriter::write_frame_clusters`] adds to a frame.
pub const CLUSTER_FIELDS: [XdmfField; 2] = [
    ("attached", "Scalar", 1, "UChar", 1),
    ("cluster", "Scalar", 1, "UInt", 8),
];

/// Appends the XDMF grid of one particle frame to `s`: its points and every per-particle
/// dataset it has; a frame without particles is an empty grid (the readers refuse data
/// items of zero rows).
fn particle_grid(s: &mut String, h5: &str, frame: &Frame) {
    let Frame {
        time,
        particles: n,
        name,
        clusters,
    } = frame;
    let _ = write!(
        s,
        "<Grid Name=\"{name}\" GridType=\"Uniform\">\n<Time Value=\"{time:e}\"/>\n\
         <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{n}\"/>\n"
    );
    if *n == 0 {
        s.push_str("<Geometry GeometryType=\"XYZ\"/>\n</Grid>\n");
        return;
    }
    let base = format!("{h5}:/frames/{name}/particles");
    let _ = writeln!(
        s,
        "<Geometry GeometryType=\"XYZ\"><DataItem Dimensions=\"{n} 3\" NumberType=\"Float\" \
         Precision=\"8\" Format=\"HDF\">{base}/position</DataItem></Geometry>"
    );
    let extra: &[XdmfField] = if *clusters { &CLUSTER_FIELDS } else { &[] };
    for (field, kind, components, number, precision) in PARTICLE_FIELDS.iter().chain(extra) {
        let dims = if *components == 1 {
            format!("{n}")
        } else {
            format!("{n} {components}")
        };
        let _ = writeln!(
            s,
            "<Attribute Name=\"{field}\" AttributeType=\"{kind}\" Center=\"Node\"><DataItem \
             Dimensions=\"{dims}\" NumberType=\"{number}\" Precision=\"{precision}\" \
             Format=\"HDF\">{base}/{field}</DataItem></Attribute>"
        );
    }
    s.push_str("</Grid>\n");
}

impl RunWriter {
    pub(super) fn write_xdmf(&self) -> Result<()> {
        let h5 = self
            .path
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut s = String::from(
            "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n<Domain>\n<Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n",
        );
        for frame in &self.frames {
            particle_grid(&mut s, &h5, frame);
        }
        s.push_str("</Grid>\n");
        if !self.fluid_frames.is_empty() {
            s.push_str(
                "<Grid Name=\"fluid\" GridType=\"Collection\" CollectionType=\"Temporal\">\n",
            );
            for (time, name, [nx, ny, nz], lo, h) in &self.fluid_frames {
                let base = format!("{h5}:/frames/{name}/fluid");
                let cells = format!("{nz} {ny} {nx}");
                let _ = write!(
                    s,
                    "<Grid Name=\"fluid {name}\" GridType=\"Uniform\">\n<Time Value=\"{time:e}\"/>\n\
                     <Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"{} {} {}\"/>\n\
                     <Geometry GeometryType=\"ORIGIN_DXDYDZ\">\
                     <DataItem Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">{:e} {:e} {:e}</DataItem>\
                     <DataItem Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">{:e} {:e} {:e}</DataItem>\
                     </Geometry>\n\
                     <Attribute Name=\"fluid_velocity\" AttributeType=\"Vector\" Center=\"Cell\"><DataItem Dimensions=\"{cells} 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{base}/velocity</DataItem></Attribute>\n\
                     <Attribute Name=\"pressure\" AttributeType=\"Scalar\" Center=\"Cell\"><DataItem Dimensions=\"{cells}\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{base}/pressure</DataItem></Attribute>\n\
                     <Attribute Name=\"voidage\" AttributeType=\"Scalar\" Center=\"Cell\"><DataItem Dimensions=\"{cells}\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{base}/voidage</DataItem></Attribute>\n\
                     </Grid>\n",
                    nz + 1,
                    ny + 1,
                    nx + 1,
                    lo.z,
                    lo.y,
                    lo.x,
                    h.z,
                    h.y,
                    h.x
                );
            }
            s.push_str("</Grid>\n");
        }
        s.push_str("</Domain>\n</Xdmf>\n");
        let xdmf = self.path.with_extension("xdmf");
        std::fs::write(&xdmf, s).map_err(|e| Error::Io {
            path: xdmf.display().to_string(),
            reason: e.to_string(),
        })
    }
}
