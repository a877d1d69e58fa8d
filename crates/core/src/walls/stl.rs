//! Reading STL files (ASCII or binary, through `stl_io`) into mesh walls.
//!
//! STL stores `f32` coordinates: about 7 significant digits, so a chip drawn in µm with
//! features at 100 µm is exact to ~1e-11 m — below the 0.1 nm gaps the contacts resolve, as
//! long as the file is in µm (or mm) and `scale` brings it to metres. A file written in
//! metres has the same relative precision.

use std::fs::File;
use std::io::{BufReader, Read};
use std::path::Path;

use super::WallShape;
use super::mesh::weld;
use crate::Vec3;
use crate::error::{Check, Error, Result};

/// Refuses a file that is neither ASCII STL (it begins with `solid`) nor binary STL (an
/// 80-byte header, a triangle count n and exactly 50 n bytes of triangles): a garbage or
/// truncated file gets its sizes in the error instead of the reader's "failed to fill
/// whole buffer".
fn check_format(path: &Path, name: &str) -> Result<()> {
    let io_error = |e: std::io::Error| Error::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    };
    let mut head = Vec::with_capacity(84);
    File::open(path)
        .map_err(io_error)?
        .take(84)
        .read_to_end(&mut head)
        .map_err(io_error)?;
    let size = std::fs::metadata(path).map_err(io_error)?.len();
    let binary = (head.len() == 84).then(|| {
        let n = u32::from_le_bytes([head[80], head[81], head[82], head[83]]);
        84 + 50 * u64::from(n)
    });
    if binary == Some(size) || head.trim_ascii_start().starts_with(b"solid") {
        return Ok(());
    }
    Err(Error::Invalid {
        parameter: name.into(),
        reason: match binary {
            Some(want) => format!(
                "not an STL file: it does not begin with 'solid' (ASCII STL), and as binary STL its header \
                 announces {} triangles, {want} bytes, where the file has {size} bytes (truncated or not STL)",
                (want - 84) / 50
            ),
            None => format!(
                "not an STL file: {size} bytes, shorter than a binary STL's 84-byte header, and not \
                 beginning with 'solid' (ASCII STL)"
            ),
        },
    })
}

/// Reads an ASCII or binary STL and makes a [`WallShape::Mesh`] of it; coordinates are
/// multiplied by `scale` to give metres (1 for a file in m, 1e-6 for µm, 1e-3 for mm).
///
/// The mesh is checked: a file with no triangles, non-finite or zero-area triangles is
/// refused. It is *closed* when every edge is shared by exactly two triangles; a closed
/// mesh must then be wound consistently and is returned wound outwards with
/// `closed: true`, an open one with `closed: false` — unless `require_closed`, which
/// refuses it, naming its number of boundary edges. Exactly equal vertices are merged.
/// Errors name the file.
pub fn load_stl(path: &Path, scale: f64, require_closed: bool) -> Result<WallShape> {
    let scale = Check::new("scale", "m per file unit", scale).positive()?;
    let io_error = |e: std::io::Error| Error::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    };
    let name = format!("STL file {}", path.display());
    check_format(path, &name)?;
    let mut reader = BufReader::new(File::open(path).map_err(io_error)?);
    let stl = stl_io::read_stl(&mut reader).map_err(|e| Error::Invalid {
        parameter: name.clone(),
        reason: format!("not a readable STL file ({e})"),
    })?;
    let vertices: Vec<Vec3> = stl
        .vertices
        .iter()
        .map(|v| Vec3::new(v[0].into(), v[1].into(), v[2].into()) * scale)
        .collect();
    let index = |i: usize| {
        u32::try_from(i).map_err(|_| Error::Invalid {
            parameter: name.clone(),
            reason: format!(
                "{} vertices are more than 32-bit indices hold",
                vertices.len()
            ),
        })
    };
    let triangles = stl
        .faces
        .iter()
        .map(|f| {
            let [a, b, c] = f.vertices;
            Ok([index(a)?, index(b)?, index(c)?])
        })
        .collect::<Result<Vec<_>>>()?;
    let mut welded = weld(&name, &vertices, &triangles)?;
    let closed = welded.topology.is_closed();
    if closed || require_closed {
        welded.make_solid(&name)?;
    }
    Ok(welded.into_shape(closed))
}
