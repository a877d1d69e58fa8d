//! Walls: the solid boundaries particles touch — planes, boxes, square pillars, cylinders
//! (SPEC §6), spheres (a collector) and triangle meshes read from STL for arbitrary chips.
//!
//! # Queries
//! The DEM wall loop asks [`Wall::contacts`] for every particle near a wall at every step:
//! where the sphere centre is relative to the surface ([`WallContact`]: signed distance,
//! unit normal towards the wall, closest surface point). Primitives answer with at most one
//! contact; a mesh answers with one contact per *local minimum* of the centre-to-surface
//! distance, so that a sphere over an edge shared by two triangles gets one contact and a
//! sphere in a concave corner gets one per face it touches (the rule is in the `mesh`
//! module). No query allocates: results go into a caller-provided buffer, and the mesh
//! keeps its per-thread scratch between calls.
//!
//! # Cost (measured, 2-core Xeon, release; `walls::tests::timing`)
//! Plane ≈ 8 ns, box/pillar ≈ 20 ns, cylinder ≈ 30 ns per query. A mesh query costs a BVH
//! descent plus a projection per triangle within `max_distance`: ≈ 15 ns when the centre
//! is out of reach of the whole mesh, ≈ 300 ns in the passages of a 10 × 10 pillar array
//! meshed as 1200 triangles, ≈ 1.2 µs over a 10k-triangle floor with 1.4 µm cells and
//! ≈ 4 µs against a finely meshed sphere (≈ 30 triangles within 2.2 µm). Chips made of
//! boxes are cheaper as primitives than as meshes.
//!
//! # Precision
//! Everything is `f64`; boxes and cylinders work in coordinates local to the shape (its
//! centre or mid-point), planes and meshes in world coordinates, so rounding stays at
//! ~1e-16 of the coordinates: gaps of 0.1 nm are resolved in a 1e-4 m domain with six
//! orders of margin (tested for plane, box and mesh). STL files hold `f32` vertices, see
//! [`load_stl`].
//!
//! # parry3d
//! Boxes, pillars and cylinders project points with `parry3d_f64`'s `Cuboid` and
//! `Cylinder`, meshes with its `TriMesh` (BVH, triangle projection, pseudo-normals for the
//! inside test). Planes are analytic. parry uses `glam` vectors; conversion to and from
//! [`Vec3`] happens at the edges of these modules only.

mod inside_grid;
mod mesh;
pub mod mobility;
mod primitives;
mod stl;

pub use stl::load_stl;

use serde::{Deserialize, Serialize};

use crate::Vec3;
use crate::error::Result;
use mesh::MeshWall;
use primitives::{BoxWall, CylinderWall, PlaneWall, SphereWall};

/// Where a sphere centre is relative to a wall surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallContact {
    /// Distance from the centre to the surface, m (negative when the centre is inside the
    /// solid). The overlap of a sphere of radius `a` is `a - distance`.
    pub distance: f64,
    /// Unit normal from the particle centre towards the wall (the direction the wall pushes
    /// back against): the wall's force on the particle points along `-normal`. Inside the
    /// solid it points deeper in, so that `-normal` still pushes the particle out.
    pub normal: Vec3,
    /// The closest surface point, m.
    pub point: Vec3,
}

/// The geometry of a wall, as configured and stored in output files (plain data).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum WallShape {
    /// Infinite plane through `point` with unit `normal` pointing into the fluid (particles
    /// live on the normal's side; the solid is the half-space behind). A non-unit normal is
    /// normalised by [`Wall::new`].
    Plane {
        /// A point of the plane, m.
        point: Vec3,
        /// Normal pointing into the fluid.
        normal: Vec3,
    },
    /// Solid axis-aligned box obstacle `[lo, hi]` (particles outside).
    SolidBox {
        /// Lower corner, m.
        lo: Vec3,
        /// Upper corner, m (every component greater than `lo`'s).
        hi: Vec3,
    },
    /// Square (rectangular) pillar: a solid box whose axis is `axis` (0 = x, 1 = y, 2 = z),
    /// with its cross-section centred at `centre` (the two other coordinates, in increasing
    /// axis order) with half widths `half_width`, spanning `[from, to]` along the axis.
    Pillar {
        /// Axis index, 0, 1 or 2.
        axis: usize,
        /// Centre of the cross-section, m (the two other coordinates in increasing order).
        centre: [f64; 2],
        /// Half widths of the cross-section, m (same order as `centre`).
        half_width: [f64; 2],
        /// Start along the axis, m.
        from: f64,
        /// End along the axis, m (greater than `from`).
        to: f64,
    },
    /// Solid finite cylinder (particles outside).
    Cylinder {
        /// Centre of the base disc, m.
        base: Vec3,
        /// Axis from the base towards the top (normalised by [`Wall::new`]).
        axis: Vec3,
        /// Radius, m.
        radius: f64,
        /// Height along the axis, m.
        height: f64,
    },
    /// Solid sphere (particles outside), e.g. a filter-bed collector.
    Sphere {
        /// Centre, m.
        centre: Vec3,
        /// Radius, m.
        radius: f64,
    },
    /// Triangle mesh, e.g. from [`load_stl`]. An open mesh (`closed == false`) is a
    /// two-sided surface: particles may be on either side and distances are never negative.
    /// A closed mesh bounds a solid, particles live outside and distances inside are
    /// negative; it must be *closed* (every edge shared by exactly two triangles) and
    /// consistently wound (either way round: an inward-wound mesh is turned outwards).
    Mesh {
        /// Vertices, m.
        vertices: Vec<Vec3>,
        /// Triangles as indices into `vertices`.
        triangles: Vec<[u32; 3]>,
        /// Whether the mesh bounds a solid.
        closed: bool,
    },
}

/// A validated wall with its query structure (a BVH for meshes).
#[derive(Clone, Debug)]
pub struct Wall {
    /// Name of the wall, as the user sees it in errors and outputs.
    pub name: String,
    shape: WallShape,
    geometry: Geometry,
}

/// The query form of each shape.
#[derive(Clone, Debug)]
enum Geometry {
    Plane(PlaneWall),
    Box(BoxWall),
    Cylinder(CylinderWall),
    Sphere(SphereWall),
    Mesh(Box<MeshWall>),
}

impl Wall {
    /// Validates `shape` and builds its query structure. Refused: non-finite numbers, zero
    /// normals or axes, `lo ≥ hi` on any axis, non-positive widths, radii or heights,
    /// `from ≥ to`, an axis index other than 0, 1, 2; meshes with no triangle, indices out of
    /// range, zero-area triangles, and `closed` meshes that are open or inconsistently
    /// wound. Error messages start with the wall's name.
    pub fn new(name: impl Into<String>, shape: WallShape) -> Result<Self> {
        let name = name.into();
        let geometry = match &shape {
            WallShape::Plane { point, normal } => {
                Geometry::Plane(PlaneWall::new(&name, point, normal)?)
            }
            WallShape::SolidBox { lo, hi } => Geometry::Box(BoxWall::new(&name, lo, hi)?),
            WallShape::Pillar {
                axis,
                centre,
                half_width,
                from,
                to,
            } => Geometry::Box(BoxWall::pillar(
                &name,
                *axis,
                *centre,
                *half_width,
                *from,
                *to,
            )?),
            WallShape::Cylinder {
                base,
                axis,
                radius,
                height,
            } => Geometry::Cylinder(CylinderWall::new(&name, base, axis, *radius, *height)?),
            WallShape::Sphere { centre, radius } => {
                Geometry::Sphere(SphereWall::new(&name, centre, *radius)?)
            }
            WallShape::Mesh {
                vertices,
                triangles,
                closed,
            } => Geometry::Mesh(Box::new(MeshWall::new(
                &name, vertices, triangles, *closed,
            )?)),
        };
        Ok(Self {
            name,
            shape,
            geometry,
        })
    }

    /// The shape this wall was built from (read only: the query structure depends on it).
    pub fn shape(&self) -> &WallShape {
        &self.shape
    }

    /// Every contact of a sphere centred at `centre` whose surface distance is below
    /// `max_distance` (m), pushed into `out` (cleared first). Primitives give at most one;
    /// a mesh gives one per distinct touched feature (face, edge or vertex that is a local
    /// minimum of the distance; see the `mesh` module). A centre inside a solid always gets
    /// its nearest surface point, however deep; inside a closed mesh, also every other face
    /// within `max_distance`. Does not allocate once `out` has capacity (a mesh keeps a
    /// per-thread scratch buffer).
    pub fn contacts(&self, centre: &Vec3, max_distance: f64, out: &mut Vec<WallContact>) {
        out.clear();
        let single = match &self.geometry {
            Geometry::Plane(plane) => plane.contact(centre),
            Geometry::Box(cuboid) => cuboid.contact(centre),
            Geometry::Cylinder(cylinder) => cylinder.contact(centre),
            Geometry::Sphere(sphere) => sphere.contact(centre),
            Geometry::Mesh(mesh) => return mesh.contacts(centre, max_distance, out),
        };
        if single.distance < max_distance {
            out.push(single);
        }
    }

    /// Axis-aligned bounding box `(lo, hi)` of the solid, m, for binning walls. A plane's
    /// solid is a half-space: infinite along the plane and behind it, bounded only on the
    /// fluid side when its normal is along a coordinate axis.
    pub fn aabb(&self) -> (Vec3, Vec3) {
        match &self.geometry {
            Geometry::Plane(plane) => plane.aabb(),
            Geometry::Box(cuboid) => cuboid.aabb(),
            Geometry::Cylinder(cylinder) => cylinder.aabb(),
            Geometry::Sphere(sphere) => sphere.aabb(),
            Geometry::Mesh(mesh) => mesh.aabb(),
        }
    }

    /// Whether `p` is inside the solid or on its surface (a plane's solid is the half-space
    /// behind it; an open mesh contains nothing).
    pub fn contains(&self, p: &Vec3) -> bool {
        match &self.geometry {
            Geometry::Plane(plane) => plane.contains(p),
            Geometry::Box(cuboid) => cuboid.contains(p),
            Geometry::Cylinder(cylinder) => cylinder.contains(p),
            Geometry::Sphere(sphere) => sphere.contains(p),
            Geometry::Mesh(mesh) => mesh.contains(p),
        }
    }
}

/// Our vector as parry's.
fn to_parry(v: &Vec3) -> parry3d_f64::math::Vector {
    parry3d_f64::math::Vector::new(v.x, v.y, v.z)
}

/// parry's vector as ours.
fn from_parry(v: parry3d_f64::math::Vector) -> Vec3 {
    Vec3::new(v.x, v.y, v.z)
}

#[cfg(test)]
mod tests;
