//! Triangle-mesh walls on parry's `TriMesh` (its BVH finds the triangles near a sphere).
//!
//! # Which contacts a sphere gets
//! Every triangle within `max_distance` of the centre `c` is projected on; each projection
//! `q` lands on the triangle's face, one of its edges or one of its vertices. It is kept only
//! if it is a *local minimum* of the distance over the whole surface, that is, if every
//! other triangle containing `q` projects `c` onto `q` too — a Voronoi-region test on the
//! neighbours: no vertex `w` of a triangle sharing the edge (or vertex) of `q` may have
//! `(c - q)·(w - q) > 0`. So
//! - a face projection is always kept;
//! - an edge projection is dropped when the sphere is over a neighbour's face (the flat
//!   diagonal of a quad, or the floor of a concave corner seen from its wall);
//! - a vertex projection is dropped likewise.
//!
//! Survivors whose points coincide within `1e-12` of the mesh size are merged (two
//! triangles projecting onto their shared edge or vertex, or disagreeing by a rounding
//! error about which side of it the point falls), and the nearest projection is always
//! kept. Over a convex edge or corner this gives one contact, in a concave corner one per
//! face, like the walls the mesh stands for.
//!
//! # Closed meshes
//! A closed mesh is wound outwards (an inward-wound one is flipped) and uses parry's
//! angle-weighted pseudo-normals: the centre is inside when it lies behind the pseudo-normal
//! of its nearest feature (Bærentzen & Aanæs 2005), and then all its contacts get negative
//! distances. From inside, every face within reach is a local minimum, so a centre that
//! has sunk into a corner region gets one contact per face within `max_distance` (a
//! primitive box gives the nearest only). Features whose pseudo-normal faces away from the
//! centre's side are skipped (they are seen through the solid). When no triangle is within
//! `max_distance`, the [`InsideGrid`] tells in a few ns whether the centre may be inside;
//! only then is the nearest surface point searched for with parry's BVH projection
//! (slow — tens of µs for a centre deep in a finely meshed solid — but that is a particle
//! which has already tunnelled in).
//!
//! Adjacency is by vertex index: exactly equal vertices are merged first, so meshes with
//! T-junctions (a vertex in the middle of a neighbour's edge) are not stitched.

use std::cell::RefCell;
use std::collections::HashMap;
use std::fmt;

use parry3d_f64::math::Vector;
use parry3d_f64::partitioning::BvhNode;
use parry3d_f64::query::{PointQuery, PointQueryWithLocation};
use parry3d_f64::shape::{TriMesh, TriMeshFlags, TrianglePointLocation};

use super::inside_grid::{InsideGrid, Label};
use super::primitives::finite_vec;
use super::{WallContact, WallShape, from_parry, to_parry};
use crate::Vec3;
use crate::error::{Error, Result};

/// Relative tolerance (of the mesh size) below which two contact points are one, and below
/// which a centre-to-surface vector is too short to give a direction.
const TOLERANCE: f64 = 1e-12;

/// What the edges of a mesh say about it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Topology {
    /// Edges of only one triangle.
    pub(super) boundary_edges: usize,
    /// Edges of three or more triangles.
    pub(super) non_manifold_edges: usize,
    /// Edges of two triangles that both run along it the same way (inconsistent winding).
    pub(super) misoriented_edges: usize,
}

impl Topology {
    /// Every edge is shared by exactly two triangles.
    pub(super) fn is_closed(&self) -> bool {
        self.boundary_edges == 0 && self.non_manifold_edges == 0
    }
}

/// A validated mesh with exactly equal vertices merged.
pub(super) struct Welded {
    vertices: Vec<Vector>,
    triangles: Vec<[u32; 3]>,
    pub(super) topology: Topology,
}

impl Welded {
    /// Lower and upper corners of the vertices' box, and the mesh size (the larger of the
    /// box diagonal and the largest coordinate magnitude: what rounding scales with).
    fn bounds(&self) -> (Vector, Vector, f64) {
        let (lo, hi) = self.vertices.iter().fold(
            (
                Vector::splat(f64::INFINITY),
                Vector::splat(f64::NEG_INFINITY),
            ),
            |(lo, hi), v| (lo.min(*v), hi.max(*v)),
        );
        let size = (hi - lo).length().max(lo.abs().max(hi.abs()).max_element());
        (lo, hi, size)
    }

    /// Checks that the mesh bounds a solid (closed, consistently wound, with volume) and
    /// winds it outwards.
    pub(super) fn make_solid(&mut self, name: &str) -> Result<()> {
        let invalid = |reason: String| Error::Invalid {
            parameter: name.to_string(),
            reason,
        };
        let topology = self.topology;
        if !topology.is_closed() {
            return Err(invalid(format!(
                "the mesh is not closed: {} boundary edges (of one triangle only) and {} \
                 non-manifold edges (of three or more triangles); a solid needs every edge \
                 shared by exactly two triangles",
                topology.boundary_edges, topology.non_manifold_edges
            )));
        }
        if topology.misoriented_edges > 0 {
            return Err(invalid(format!(
                "the closed mesh is not wound consistently: on {} edges both triangles run \
                 the same way; re-export it with consistent facet orientation",
                topology.misoriented_edges
            )));
        }
        let (lo, hi, size) = self.bounds();
        let centre = (lo + hi) / 2.0;
        let volume: f64 = self
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| self.vertices[v as usize] - centre);
                a.dot(b.cross(c)) / 6.0
            })
            .sum();
        if volume.abs() <= TOLERANCE * size.powi(3) {
            return Err(invalid("the closed mesh encloses no volume".into()));
        }
        if volume < 0.0 {
            for t in &mut self.triangles {
                t.swap(1, 2);
            }
        }
        Ok(())
    }

    /// The mesh as a wall shape.
    pub(super) fn into_shape(self, closed: bool) -> WallShape {
        WallShape::Mesh {
            vertices: self.vertices.into_iter().map(from_parry).collect(),
            triangles: self.triangles,
            closed,
        }
    }
}

/// Validates a mesh (named `name` in errors) and merges its exactly equal vertices. Refused:
/// no triangle, non-finite vertices, indices out of range, zero-area triangles.
pub(super) fn weld(name: &str, vertices: &[Vec3], triangles: &[[u32; 3]]) -> Result<Welded> {
    let invalid = |reason: String| Error::Invalid {
        parameter: name.to_string(),
        reason,
    };
    if triangles.is_empty() {
        return Err(invalid("the mesh has no triangles".into()));
    }
    for (i, v) in vertices.iter().enumerate() {
        finite_vec(name, &format!("vertices[{i}]"), v)?;
    }
    let mut index_of = HashMap::with_capacity(vertices.len());
    let mut welded = Vec::with_capacity(vertices.len());
    let mut new_index = Vec::with_capacity(vertices.len());
    for v in vertices {
        // `+ 0.0` turns -0.0 into 0.0, so that the bit patterns of equal numbers are equal.
        let key = [v.x, v.y, v.z].map(|x| (x + 0.0).to_bits());
        let index = *index_of.entry(key).or_insert_with(|| {
            welded.push(to_parry(v));
            welded.len() as u32 - 1
        });
        new_index.push(index);
    }
    let mut out = Vec::with_capacity(triangles.len());
    let (mut degenerate, mut first_degenerate) = (0, None);
    for (t, tri) in triangles.iter().enumerate() {
        if let Some(&v) = tri.iter().find(|&&v| v as usize >= vertices.len()) {
            return Err(invalid(format!(
                "triangle {t} refers to vertex {v} but there are {} vertices",
                vertices.len()
            )));
        }
        let tri = tri.map(|v| new_index[v as usize]);
        let [a, b, c] = tri.map(|v| welded[v as usize]);
        let longest = (b - a).length().max((c - b).length()).max((a - c).length());
        if (b - a).cross(c - a).length() <= TOLERANCE * longest * longest {
            degenerate += 1;
            first_degenerate.get_or_insert(t);
        }
        out.push(tri);
    }
    if let Some(t) = first_degenerate {
        return Err(invalid(format!(
            "{degenerate} of {} triangles are degenerate (zero area or repeated vertices), \
             the first is triangle {t}",
            triangles.len()
        )));
    }
    let topology = topology(&out);
    Ok(Welded {
        vertices: welded,
        triangles: out,
        topology,
    })
}

/// Counts boundary, non-manifold and inconsistently wound edges.
fn topology(triangles: &[[u32; 3]]) -> Topology {
    // (uses along increasing vertex index, uses along decreasing) per undirected edge.
    let mut uses: HashMap<(u32, u32), (u32, u32)> = HashMap::with_capacity(3 * triangles.len());
    for tri in triangles {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            let entry = uses.entry((a.min(b), a.max(b))).or_default();
            if a < b {
                entry.0 += 1;
            } else {
                entry.1 += 1;
            }
        }
    }
    let mut topology = Topology {
        boundary_edges: 0,
        non_manifold_edges: 0,
        misoriented_edges: 0,
    };
    for &(up, down) in uses.values() {
        match up + down {
            1 => topology.boundary_edges += 1,
            2 if up != down => topology.misoriented_edges += 1,
            2 => {}
            _ => topology.non_manifold_edges += 1,
        }
    }
    topology
}

/// Which triangles share each edge and each vertex (compressed rows).
#[derive(Clone)]
struct Adjacency {
    /// The edge index of each triangle's edges AB, BC, CA.
    triangle_edges: Vec<[u32; 3]>,
    /// Triangles of edge `e`: `edge_triangles[edge_start[e]..edge_start[e + 1]]`.
    edge_start: Vec<u32>,
    edge_triangles: Vec<u32>,
    /// Triangles of vertex `v`, likewise.
    vertex_start: Vec<u32>,
    vertex_triangles: Vec<u32>,
}

impl Adjacency {
    fn new(triangles: &[[u32; 3]], n_vertices: usize) -> Self {
        let mut edge_index = HashMap::with_capacity(3 * triangles.len() / 2);
        let triangle_edges: Vec<[u32; 3]> = triangles
            .iter()
            .map(|t| {
                [0, 1, 2].map(|k| {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    let next = edge_index.len() as u32;
                    *edge_index.entry((a.min(b), a.max(b))).or_insert(next)
                })
            })
            .collect();
        let (edge_start, edge_triangles) = compressed_rows(
            edge_index.len(),
            triangle_edges.iter().map(|e| e.as_slice()),
        );
        let (vertex_start, vertex_triangles) =
            compressed_rows(n_vertices, triangles.iter().map(|t| t.as_slice()));
        Self {
            triangle_edges,
            edge_start,
            edge_triangles,
            vertex_start,
            vertex_triangles,
        }
    }

    /// The triangles of edge `local` of `triangle`.
    fn edge(&self, triangle: u32, local: usize) -> &[u32] {
        let e = self.triangle_edges[triangle as usize][local] as usize;
        &self.edge_triangles[self.edge_start[e] as usize..self.edge_start[e + 1] as usize]
    }

    /// The triangles of vertex `v`.
    fn vertex(&self, v: u32) -> &[u32] {
        let v = v as usize;
        &self.vertex_triangles[self.vertex_start[v] as usize..self.vertex_start[v + 1] as usize]
    }
}

/// Compressed rows: row `r < n` lists, in increasing order, the positions of the `members`
/// that contain `r`.
fn compressed_rows<'a>(
    n: usize,
    members: impl Iterator<Item = &'a [u32]> + Clone,
) -> (Vec<u32>, Vec<u32>) {
    let mut start = vec![0u32; n + 1];
    for row in members.clone().flatten() {
        start[*row as usize + 1] += 1;
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut list = vec![0; start[n] as usize];
    for (t, rows) in members.enumerate() {
        for row in rows {
            list[fill[*row as usize] as usize] = t as u32;
            fill[*row as usize] += 1;
        }
    }
    (start, list)
}

/// The part of a triangle a projection landed on.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Feature {
    Face,
    /// Edge `local` of the triangle, in parry's numbering: 0 = AB, 1 = BC, 2 = CA.
    Edge(usize),
    /// Vertex, by its global index.
    Vertex(u32),
}

/// One triangle's projection of a centre.
#[derive(Clone, Copy, Debug)]
struct Candidate {
    triangle: u32,
    feature: Feature,
    point: Vector,
    distance: f64,
}

thread_local! {
    /// Candidates of the current query; kept between queries so that none allocates.
    static SCRATCH: RefCell<Vec<Candidate>> = const { RefCell::new(Vec::new()) };
}

/// A mesh wall: parry `TriMesh` (BVH; pseudo-normals when closed), unit face normals,
/// adjacency, and for a closed mesh the inside grid.
#[derive(Clone)]
pub(super) struct MeshWall {
    mesh: TriMesh,
    face_normals: Vec<Vector>,
    adjacency: Adjacency,
    /// The voxel classification of a closed mesh (`None`: open).
    inside: Option<InsideGrid>,
    /// Absolute length tolerance, m (`TOLERANCE` × mesh size).
    tolerance: f64,
    lo: Vec3,
    hi: Vec3,
}

impl fmt::Debug for MeshWall {
    /// A summary: the arrays are large.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("MeshWall")
            .field("triangles", &self.mesh.num_triangles())
            .field("vertices", &self.mesh.vertices().len())
            .field("closed", &self.inside.is_some())
            .field("lo", &self.lo)
            .field("hi", &self.hi)
            .finish_non_exhaustive()
    }
}

impl MeshWall {
    /// Validates the mesh ([`weld`]); a `closed` one must be closed and consistently wound,
    /// and is turned outwards if wound inwards.
    pub(super) fn new(
        name: &str,
        vertices: &[Vec3],
        triangles: &[[u32; 3]],
        closed: bool,
    ) -> Result<Self> {
        let mut welded = weld(name, vertices, triangles)?;
        if closed {
            welded.make_solid(name)?;
        }
        let (lo, hi, size) = welded.bounds();
        let Welded {
            vertices,
            triangles,
            ..
        } = welded;
        let face_normals = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| vertices[v as usize]);
                (b - a).cross(c - a).normalize()
            })
            .collect();
        let adjacency = Adjacency::new(&triangles, vertices.len());
        let flags = if closed {
            TriMeshFlags::ORIENTED
        } else {
            TriMeshFlags::empty()
        };
        let mesh = TriMesh::with_flags(vertices, triangles, flags).map_err(|e| Error::Invalid {
            parameter: name.to_string(),
            reason: format!("parry refused the mesh: {e}"),
        })?;
        let inside = closed.then(|| {
            let corners = mesh.triangles().map(|t| [t.a, t.b, t.c]);
            InsideGrid::new(lo, hi, corners, |p| mesh.contains_local_point(p))
        });
        Ok(Self {
            mesh,
            face_normals,
            adjacency,
            inside,
            tolerance: TOLERANCE * size,
            lo: from_parry(lo),
            hi: from_parry(hi),
        })
    }

    /// The contacts of a centre `c` below `max_distance`, pushed into `out` (already clear).
    pub(super) fn contacts(&self, c: &Vec3, max_distance: f64, out: &mut Vec<WallContact>) {
        let pc = to_parry(c);
        SCRATCH.with_borrow_mut(|candidates| {
            candidates.clear();
            self.gather(pc, max_distance.max(0.0), candidates);
            let Some(nearest) = candidates
                .iter()
                .min_by(|x, y| x.distance.total_cmp(&y.distance))
            else {
                out.extend(
                    self.deep_inside(pc)
                        .filter(|contact| contact.distance < max_distance),
                );
                return;
            };
            let inside = self.inside.is_some()
                && (pc - nearest.point).dot(self.pseudo_normal(nearest)) <= 0.0;
            let mut push = |contact: WallContact| {
                if contact.distance < max_distance
                    && out
                        .iter()
                        .all(|o| (o.point - contact.point).norm() > self.tolerance)
                {
                    out.push(contact);
                }
            };
            for candidate in candidates.iter() {
                if self.is_local_minimum(candidate, pc) {
                    if let Some(contact) = self.contact(candidate, pc, inside) {
                        push(contact);
                    }
                }
            }
            // The nearest point is a local minimum whatever rounding did to the tests.
            if let Some(contact) = self.contact(nearest, pc, inside) {
                push(contact);
            }
        });
    }

    /// Projections on every triangle within `radius` of `pc`.
    fn gather(&self, pc: Vector, radius: f64, candidates: &mut Vec<Candidate>) {
        let r2 = radius * radius;
        let near = |node: &BvhNode| {
            let gap = (node.mins() - pc).max(pc - node.maxs()).max(Vector::ZERO);
            gap.length_squared() <= r2
        };
        for triangle in self.mesh.bvh().leaves(near) {
            let (proj, location) = self
                .mesh
                .triangle(triangle)
                .project_local_point_and_get_location(pc, false);
            let distance = (proj.point - pc).length();
            if distance <= radius {
                candidates.push(Candidate {
                    triangle,
                    feature: self.feature(triangle, location),
                    point: proj.point,
                    distance,
                });
            }
        }
    }

    /// The feature of `triangle` a projection landed on, from its barycentric coordinates:
    /// a coordinate below `TOLERANCE` counts as zero, so that a point on an edge is on the
    /// edge even when the centre lies exactly on a Voronoi boundary of the triangle.
    fn feature(&self, triangle: u32, location: TrianglePointLocation) -> Feature {
        let Some(b) = location.barycentric_coordinates() else {
            return Feature::Face;
        };
        match b.map(|x| x > TOLERANCE) {
            [true, true, true] => Feature::Face,
            [true, true, false] => Feature::Edge(0),
            [false, true, true] => Feature::Edge(1),
            [true, false, true] => Feature::Edge(2),
            _ => {
                let k = (0..3).fold(0, |best, k| if b[k] > b[best] { k } else { best });
                Feature::Vertex(self.mesh.indices()[triangle as usize][k])
            }
        }
    }

    /// Whether a candidate is a local minimum of the distance from `pc` over the surface:
    /// every other triangle sharing its edge or vertex `q` projects `pc` onto `q` too, that
    /// is, no vertex `w` of those triangles has `(pc - q)·(w - q) > 0`. The test allows
    /// the length tolerance (`(pc - q)` may lean towards `w` by that much): a neighbour's
    /// projection that close to `q` is merged with it afterwards, whereas a strict test
    /// could let rounding reject both triangles of an edge the centre is exactly over.
    fn is_local_minimum(&self, candidate: &Candidate, pc: Vector) -> bool {
        let (vertices, indices) = (self.mesh.vertices(), self.mesh.indices());
        let q = candidate.point;
        let to_centre = pc - q;
        let own = indices[candidate.triangle as usize];
        let projects_here = |t: &u32, feature: [u32; 2]| {
            *t == candidate.triangle
                || indices[*t as usize]
                    .iter()
                    .filter(|w| !feature.contains(w))
                    .all(|w| {
                        let along = vertices[*w as usize] - q;
                        to_centre.dot(along) <= self.tolerance * along.length()
                    })
        };
        match candidate.feature {
            Feature::Face => true,
            Feature::Edge(local) => {
                let ends = [own[local], own[(local + 1) % 3]];
                self.adjacency
                    .edge(candidate.triangle, local)
                    .iter()
                    .all(|t| projects_here(t, ends))
            }
            Feature::Vertex(v) => self
                .adjacency
                .vertex(v)
                .iter()
                .all(|t| projects_here(t, [v, v])),
        }
    }

    /// Outward pseudo-normal (not unit) of a candidate's feature; the face normal of an open
    /// mesh.
    fn pseudo_normal(&self, candidate: &Candidate) -> Vector {
        let face = self.face_normals[candidate.triangle as usize];
        let Some(pseudo) = self.mesh.pseudo_normals_if_oriented() else {
            return face;
        };
        match candidate.feature {
            Feature::Face => face,
            Feature::Edge(local) => pseudo.edges_pseudo_normal[candidate.triangle as usize][local],
            Feature::Vertex(v) => pseudo.vertices_pseudo_normal[v as usize],
        }
    }

    /// The contact of a candidate for a centre `pc` inside (closed meshes) or not; `None`
    /// for a closed mesh's feature facing away from the centre's side.
    fn contact(&self, candidate: &Candidate, pc: Vector, inside: bool) -> Option<WallContact> {
        let from_surface = pc - candidate.point;
        let d = candidate.distance;
        let pseudo = self.pseudo_normal(candidate);
        let side = from_surface.dot(pseudo);
        let has_direction = d > self.tolerance;
        let normal = if self.inside.is_some() {
            if has_direction && ((inside && side > 0.0) || (!inside && side < 0.0)) {
                return None;
            }
            match candidate.feature {
                Feature::Face => -pseudo,
                _ if has_direction && inside => from_surface / d,
                _ if has_direction => -from_surface / d,
                _ => -pseudo.normalize(),
            }
        } else {
            match candidate.feature {
                Feature::Face if side < 0.0 => pseudo,
                Feature::Face => -pseudo,
                _ if has_direction => -from_surface / d,
                _ => -pseudo,
            }
        };
        Some(WallContact {
            distance: if inside { -d } else { d },
            normal: from_parry(normal),
            point: from_parry(candidate.point),
        })
    }

    /// The nearest-surface contact of a centre inside a closed mesh (`None` outside).
    fn deep_inside(&self, pc: Vector) -> Option<WallContact> {
        if self.inside.as_ref()?.label(pc) == Label::Outside {
            return None;
        }
        let (proj, (triangle, location)) =
            self.mesh.project_local_point_and_get_location(pc, false);
        if !proj.is_inside {
            return None;
        }
        let candidate = Candidate {
            triangle,
            feature: self.feature(triangle, location),
            point: proj.point,
            distance: (proj.point - pc).length(),
        };
        self.contact(&candidate, pc, true)
    }

    /// The box of the vertices.
    pub(super) fn aabb(&self) -> (Vec3, Vec3) {
        (self.lo, self.hi)
    }

    /// Whether `p` is inside the closed mesh or on it (never for an open mesh).
    pub(super) fn contains(&self, p: &Vec3) -> bool {
        let pc = to_parry(p);
        match self.inside.as_ref().map(|grid| grid.label(pc)) {
            None | Some(Label::Outside) => false,
            Some(Label::Inside) => true,
            Some(Label::Surface) => self.mesh.contains_local_point(pc),
        }
    }
}
