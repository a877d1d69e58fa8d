//! Tests of the walls through their public API.
//!
//! Tolerances: hand-computed contacts are compared to `TOL` of the shape size (1e-12 —
//! f64 rounding of the coordinates is ~1e-16, so this is loose for rounding yet 1e6 times
//! tighter than the 0.1 nm gaps we must resolve at 1e-4 m); unit normals to 1e-12.

use std::path::PathBuf;

use super::*;

const TOL: f64 = 1e-12;
const UM: f64 = 1e-6;

fn um(x: f64, y: f64, z: f64) -> Vec3 {
    Vec3::new(x, y, z) * UM
}

fn wall(shape: WallShape) -> Wall {
    Wall::new("w", shape).unwrap()
}

/// The contacts of `centre` below `max_distance`.
fn contacts(w: &Wall, centre: &Vec3, max_distance: f64) -> Vec<WallContact> {
    let mut out = Vec::new();
    w.contacts(centre, max_distance, &mut out);
    out
}

/// The single contact of `centre` (any distance).
fn contact(w: &Wall, centre: &Vec3) -> WallContact {
    let out = contacts(w, centre, f64::INFINITY);
    assert_eq!(out.len(), 1, "{centre:?}: {out:?}");
    out[0]
}

/// Checks a contact against hand-computed values; `scale` is the length the tolerance is
/// relative to.
fn check(got: &WallContact, distance: f64, normal: Vec3, point: Vec3, scale: f64) {
    let normal = normal.normalize();
    assert!(
        (got.distance - distance).abs() <= TOL * scale,
        "distance {} != {distance}",
        got.distance
    );
    assert!(
        (got.normal - normal).norm() <= TOL,
        "normal {:?} != {normal:?}",
        got.normal
    );
    assert!((got.normal.norm() - 1.0).abs() <= TOL, "normal not unit");
    assert!(
        (got.point - point).norm() <= TOL * scale,
        "point {:?} != {point:?}",
        got.point
    );
}

/// Deterministic uniform numbers in [0, 1) (splitmix64).
struct Numbers(u64);

impl Numbers {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

// ---------------------------------------------------------------------------------------
// Plane

#[test]
fn plane_both_sides() {
    let w = wall(WallShape::Plane {
        point: um(0.0, 0.0, 5.0),
        normal: Vec3::new(0.0, 0.0, 2.0),
    });
    let s = 10.0 * UM;
    check(
        &contact(&w, &um(1.0, 2.0, 8.0)),
        3.0 * UM,
        -Vec3::z(),
        um(1.0, 2.0, 5.0),
        s,
    );
    check(
        &contact(&w, &um(1.0, 2.0, 2.0)),
        -3.0 * UM,
        -Vec3::z(),
        um(1.0, 2.0, 5.0),
        s,
    );
    assert!(w.contains(&um(0.0, 0.0, 4.0)));
    assert!(w.contains(&um(0.0, 0.0, 5.0)));
    assert!(!w.contains(&um(0.0, 0.0, 6.0)));
    let (lo, hi) = w.aabb();
    assert_eq!(hi.z, 5.0 * UM);
    assert!(lo.iter().all(|x| *x == f64::NEG_INFINITY));
    assert!(hi.x == f64::INFINITY && hi.y == f64::INFINITY);
}

#[test]
fn oblique_plane() {
    // Plane x + y = 2 (normal (1, 1, 0)/√2): the centre (3, 3, 7) is 4/√2 away.
    let w = wall(WallShape::Plane {
        point: Vec3::new(2.0, 0.0, 0.0),
        normal: Vec3::new(1.0, 1.0, 0.0),
    });
    let n = Vec3::new(1.0, 1.0, 0.0).normalize();
    check(
        &contact(&w, &Vec3::new(3.0, 3.0, 7.0)),
        4.0 / 2f64.sqrt(),
        -n,
        Vec3::new(1.0, 1.0, 7.0),
        1.0,
    );
    let (lo, hi) = w.aabb();
    assert!(lo.iter().chain(hi.iter()).all(|x| x.is_infinite()));
}

#[test]
fn plane_resolves_sub_nanometre_gaps() {
    // A wall at 100 µm and a centre 0.1 nm above it: the gap must come out to ~1e-21 m
    // (the f64 spacing at 1e-4 m is 1.4e-20 m).
    let w = wall(WallShape::Plane {
        point: um(0.0, 0.0, 100.0),
        normal: Vec3::z(),
    });
    let c = Vec3::new(37e-6, 41e-6, 100e-6 + 1e-10);
    let got = contact(&w, &c);
    assert!((got.distance - 1e-10).abs() < 3e-20, "{}", got.distance);
}

// ---------------------------------------------------------------------------------------
// Box and pillar

fn test_box() -> Wall {
    wall(WallShape::SolidBox {
        lo: um(10.0, 20.0, 30.0),
        hi: um(20.0, 40.0, 60.0),
    })
}

#[test]
fn box_face_edge_corner_inside() {
    let w = test_box();
    let s = 60.0 * UM;
    // Outside the x = 20 face.
    check(
        &contact(&w, &um(25.0, 30.0, 45.0)),
        5.0 * UM,
        -Vec3::x(),
        um(20.0, 30.0, 45.0),
        s,
    );
    // Outside the edge x = 20, y = 40: offsets (3, 4) give 5.
    check(
        &contact(&w, &um(23.0, 44.0, 45.0)),
        5.0 * UM,
        Vec3::new(-3.0, -4.0, 0.0),
        um(20.0, 40.0, 45.0),
        s,
    );
    // Outside the corner lo, offsets (2, 2, 2).
    check(
        &contact(&w, &um(8.0, 18.0, 28.0)),
        2.0 * 3f64.sqrt() * UM,
        Vec3::new(1.0, 1.0, 1.0),
        um(10.0, 20.0, 30.0),
        s,
    );
    // Inside, 2 µm from the x = 10 face (the nearest): pushed out along -x.
    check(
        &contact(&w, &um(12.0, 30.0, 45.0)),
        -2.0 * UM,
        Vec3::x(),
        um(10.0, 30.0, 45.0),
        s,
    );
    // On the z = 60 face.
    check(
        &contact(&w, &um(15.0, 30.0, 60.0)),
        0.0,
        -Vec3::z(),
        um(15.0, 30.0, 60.0),
        s,
    );
    // 0.1 nm off the x = 20 face.
    let got = contact(&w, &Vec3::new(20e-6 + 1e-10, 30e-6, 45e-6));
    assert!((got.distance - 1e-10).abs() < 1e-19, "{}", got.distance);
    assert_eq!(w.aabb(), (um(10.0, 20.0, 30.0), um(20.0, 40.0, 60.0)));
}

#[test]
fn box_contains() {
    let w = test_box();
    assert!(w.contains(&um(15.0, 30.0, 45.0)));
    assert!(w.contains(&um(20.0, 30.0, 45.0)));
    assert!(!w.contains(&um(20.1, 30.0, 45.0)));
    assert!(!w.contains(&um(15.0, 19.9, 45.0)));
}

#[test]
fn pillar_is_the_box_it_describes() {
    // Along z: cross-section (x, y) centred at (50, 60) µm, half widths (10, 5) µm.
    let pillar = wall(WallShape::Pillar {
        axis: 2,
        centre: [50.0 * UM, 60.0 * UM],
        half_width: [10.0 * UM, 5.0 * UM],
        from: 0.0,
        to: 50.0 * UM,
    });
    let s = 100.0 * UM;
    check(
        &contact(&pillar, &um(50.0, 70.0, 25.0)),
        5.0 * UM,
        -Vec3::y(),
        um(50.0, 65.0, 25.0),
        s,
    );
    check(
        &contact(&pillar, &um(63.0, 69.0, 25.0)),
        5.0 * UM,
        Vec3::new(-3.0, -4.0, 0.0),
        um(60.0, 65.0, 25.0),
        s,
    );
    check(
        &contact(&pillar, &um(50.0, 60.0, 52.0)),
        2.0 * UM,
        -Vec3::z(),
        um(50.0, 60.0, 50.0),
        s,
    );
    assert_eq!(pillar.aabb(), (um(40.0, 55.0, 0.0), um(60.0, 65.0, 50.0)));
    // Along x: the cross-section coordinates are (y, z), in that order.
    let along_x = wall(WallShape::Pillar {
        axis: 0,
        centre: [1.0, 2.0],
        half_width: [0.5, 0.25],
        from: -3.0,
        to: 3.0,
    });
    assert_eq!(
        along_x.aabb(),
        (Vec3::new(-3.0, 0.5, 1.75), Vec3::new(3.0, 1.5, 2.25))
    );
    check(
        &contact(&along_x, &Vec3::new(0.0, 1.0, 3.0)),
        0.75,
        -Vec3::z(),
        Vec3::new(0.0, 1.0, 2.25),
        3.0,
    );
    assert!(along_x.contains(&Vec3::new(2.9, 1.4, 2.2)));
}

// ---------------------------------------------------------------------------------------
// Cylinder

fn test_cylinder() -> Wall {
    wall(WallShape::Cylinder {
        base: Vec3::zeros(),
        axis: Vec3::new(0.0, 0.0, 2.0),
        radius: 10.0 * UM,
        height: 20.0 * UM,
    })
}

#[test]
fn cylinder_side_cap_rim_inside() {
    let w = test_cylinder();
    let s = 20.0 * UM;
    // Side: radial distance 15 µm.
    check(
        &contact(&w, &um(0.0, 15.0, 10.0)),
        5.0 * UM,
        -Vec3::y(),
        um(0.0, 10.0, 10.0),
        s,
    );
    check(
        &contact(&w, &um(9.0, 12.0, 5.0)),
        5.0 * UM,
        Vec3::new(-0.6, -0.8, 0.0),
        um(6.0, 8.0, 5.0),
        s,
    );
    // Caps.
    check(
        &contact(&w, &um(3.0, 4.0, 26.0)),
        6.0 * UM,
        -Vec3::z(),
        um(3.0, 4.0, 20.0),
        s,
    );
    check(
        &contact(&w, &um(0.0, 0.0, -1.0)),
        1.0 * UM,
        Vec3::z(),
        um(0.0, 0.0, 0.0),
        s,
    );
    // Rim: 3 µm out radially, 4 µm above.
    check(
        &contact(&w, &um(13.0, 0.0, 24.0)),
        5.0 * UM,
        Vec3::new(-0.6, 0.0, -0.8),
        um(10.0, 0.0, 20.0),
        s,
    );
    // Inside, nearest the side / the top cap.
    check(
        &contact(&w, &um(8.0, 0.0, 10.0)),
        -2.0 * UM,
        -Vec3::x(),
        um(10.0, 0.0, 10.0),
        s,
    );
    check(
        &contact(&w, &um(0.0, 0.0, 19.0)),
        -UM,
        -Vec3::z(),
        um(0.0, 0.0, 20.0),
        s,
    );
    // On the side.
    check(
        &contact(&w, &um(0.0, -10.0, 10.0)),
        0.0,
        Vec3::y(),
        um(0.0, -10.0, 10.0),
        s,
    );
    let (lo, hi) = w.aabb();
    assert!(
        (lo - um(-10.0, -10.0, 0.0)).norm() < TOL * s
            && (hi - um(10.0, 10.0, 20.0)).norm() < TOL * s
    );
    assert!(w.contains(&um(9.9, 0.0, 19.9)));
    assert!(!w.contains(&um(7.1, 7.1, 10.0)));
    assert!(!w.contains(&um(0.0, 0.0, 20.1)));
}

#[test]
fn oblique_cylinder() {
    let a = Vec3::new(1.0, 1.0, 0.0).normalize();
    let w = wall(WallShape::Cylinder {
        base: Vec3::new(1.0, 2.0, 3.0),
        axis: a * 7.0,
        radius: 1.0,
        height: 2.0,
    });
    let base = Vec3::new(1.0, 2.0, 3.0);
    // 3 above the axis (along z) at mid-height: 2 from the side.
    check(
        &contact(&w, &(base + a + Vec3::new(0.0, 0.0, 3.0))),
        2.0,
        -Vec3::z(),
        base + a + Vec3::z(),
        5.0,
    );
    // 0.5 beyond the top cap on the axis.
    check(
        &contact(&w, &(base + a * 2.5)),
        0.5,
        -a,
        base + a * 2.0,
        5.0,
    );
    // Exact box: extent along x is h/2·|a_x| + r·√(1 - a_x²) = 2·(1/√2).
    let (lo, hi) = w.aabb();
    let ext = Vec3::new(2f64.sqrt(), 2f64.sqrt(), 1.0);
    assert!((lo - (base + a - ext)).norm() < 1e-12 && (hi - (base + a + ext)).norm() < 1e-12);
}

// ---------------------------------------------------------------------------------------
// Validation and cut-off

#[test]
fn invalid_primitives_are_refused_with_named_parameters() {
    let cases = [
        (
            WallShape::Plane {
                point: Vec3::zeros(),
                normal: Vec3::zeros(),
            },
            "w.normal",
        ),
        (
            WallShape::SolidBox {
                lo: Vec3::new(0.0, 0.0, 1.0),
                hi: Vec3::new(1.0, 1.0, 1.0),
            },
            "w.hi.z - lo.z",
        ),
        (
            WallShape::SolidBox {
                lo: Vec3::new(f64::NAN, 0.0, 0.0),
                hi: Vec3::repeat(1.0),
            },
            "w.lo[0]",
        ),
        (
            WallShape::Pillar {
                axis: 3,
                centre: [0.0; 2],
                half_width: [1.0; 2],
                from: 0.0,
                to: 1.0,
            },
            "w.axis",
        ),
        (
            WallShape::Pillar {
                axis: 1,
                centre: [0.0; 2],
                half_width: [1.0, 0.0],
                from: 0.0,
                to: 1.0,
            },
            "w.half_width[1]",
        ),
        (
            WallShape::Pillar {
                axis: 1,
                centre: [0.0; 2],
                half_width: [1.0; 2],
                from: 1.0,
                to: 1.0,
            },
            "w.to - from",
        ),
        (
            WallShape::Cylinder {
                base: Vec3::zeros(),
                axis: Vec3::z(),
                radius: -1.0,
                height: 1.0,
            },
            "w.radius",
        ),
        (
            WallShape::Cylinder {
                base: Vec3::zeros(),
                axis: Vec3::z(),
                radius: 1.0,
                height: 0.0,
            },
            "w.height",
        ),
        (
            WallShape::Cylinder {
                base: Vec3::zeros(),
                axis: Vec3::zeros(),
                radius: 1.0,
                height: 1.0,
            },
            "w.axis",
        ),
    ];
    for (shape, parameter) in cases {
        let message = Wall::new("w", shape.clone()).unwrap_err().to_string();
        assert!(message.contains(parameter), "{shape:?}: {message}");
    }
    let message = Wall::new(
        "w",
        WallShape::Cylinder {
            base: Vec3::zeros(),
            axis: Vec3::z(),
            radius: -1.0,
            height: 1.0,
        },
    )
    .unwrap_err()
    .to_string();
    assert!(message.contains("> 0 m"), "{message}");
}

#[test]
fn max_distance_is_a_strict_cut_off() {
    let plane = wall(WallShape::Plane {
        point: Vec3::zeros(),
        normal: Vec3::z(),
    });
    let c = Vec3::new(0.0, 0.0, 3.0);
    assert_eq!(contacts(&plane, &c, 3.1).len(), 1);
    assert_eq!(contacts(&plane, &c, 3.0).len(), 0);
    assert_eq!(contacts(&plane, &c, 2.9).len(), 0);
    let cube = cube_wall(Vec3::zeros(), Vec3::repeat(1.0), true);
    let c = Vec3::new(0.5, 0.5, 1.3);
    assert_eq!(contacts(&cube, &c, 0.31).len(), 1);
    assert_eq!(contacts(&cube, &c, 0.29).len(), 0);
    // The buffer is cleared first.
    let mut out = vec![contact(&plane, &c); 3];
    cube.contacts(&c, 0.29, &mut out);
    assert!(out.is_empty());
}

// ---------------------------------------------------------------------------------------
// Meshes

/// The 12 outward-wound triangles of the box [lo, hi].
fn cube_mesh(lo: Vec3, hi: Vec3) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let vertices = (0..8)
        .map(|i| {
            Vec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            )
        })
        .collect();
    let triangles = vec![
        [0, 2, 1],
        [1, 2, 3], // z = lo
        [4, 5, 6],
        [5, 7, 6], // z = hi
        [0, 1, 4],
        [1, 5, 4], // y = lo
        [2, 6, 3],
        [3, 6, 7], // y = hi
        [0, 4, 2],
        [2, 4, 6], // x = lo
        [1, 3, 5],
        [3, 7, 5], // x = hi
    ];
    (vertices, triangles)
}

fn cube_wall(lo: Vec3, hi: Vec3, closed: bool) -> Wall {
    let (vertices, triangles) = cube_mesh(lo, hi);
    wall(WallShape::Mesh {
        vertices,
        triangles,
        closed,
    })
}

#[test]
fn cube_mesh_is_wound_outwards() {
    // Signed volume of the test cube: the triangles above must give +1.
    let (v, t) = cube_mesh(Vec3::zeros(), Vec3::repeat(1.0));
    let volume: f64 = t
        .iter()
        .map(|t| v[t[0] as usize].dot(&v[t[1] as usize].cross(&v[t[2] as usize])) / 6.0)
        .sum();
    assert!((volume - 1.0).abs() < 1e-15, "{volume}");
}

#[test]
fn closed_cube_mesh_matches_solid_box() {
    // Every point of a grid around (and inside, near the faces) the box [0,1]×[0,2]×[0,3]
    // gets the box's one contact, or none beyond the cut-off. The grid holds face, edge
    // and corner regions, and points exactly over the quads' diagonals and the edges.
    let (lo, hi) = (Vec3::zeros(), Vec3::new(1.0, 2.0, 3.0));
    let mesh = cube_wall(lo, hi, true);
    let solid = wall(WallShape::SolidBox { lo, hi });
    let max_distance = 0.35;
    let mut checked = [0; 2];
    for i in -6..=16 {
        for j in -6..=26 {
            for k in -6..=36 {
                let c = Vec3::new(i as f64, j as f64, k as f64) * 0.1;
                let want = contacts(&solid, &c, max_distance);
                // Strictly inside, the mesh sees every face within reach as a local minimum
                // (the box only the nearest), and ties between faces are broken differently.
                let mut margins = [
                    c.x - lo.x,
                    hi.x - c.x,
                    c.y - lo.y,
                    hi.y - c.y,
                    c.z - lo.z,
                    hi.z - c.z,
                ];
                margins.sort_by(f64::total_cmp);
                if margins[0] > 0.0 && (margins[1] < max_distance || margins[0] == margins[1]) {
                    continue;
                }
                let got = contacts(&mesh, &c, max_distance);
                assert_eq!(got.len(), want.len(), "{c:?}: mesh {got:?} box {want:?}");
                if let (Some(g), Some(w)) = (got.first(), want.first()) {
                    if w.distance == 0.0 {
                        // On an edge or corner the normal is a matter of convention.
                        check(g, w.distance, g.normal, w.point, 3.0);
                    } else {
                        check(g, w.distance, w.normal, w.point, 3.0);
                    }
                }
                checked[want.len()] += 1;
            }
        }
    }
    assert!(checked[0] > 1000 && checked[1] > 1000, "{checked:?}");
}

#[test]
fn cube_mesh_face_edge_corner_by_hand() {
    let w = cube_wall(Vec3::zeros(), Vec3::repeat(1.0), true);
    // Over the centre of the z = 1 face (on the diagonal of its two triangles).
    check(
        &contact(&w, &Vec3::new(0.5, 0.5, 1.2)),
        0.2,
        -Vec3::z(),
        Vec3::new(0.5, 0.5, 1.0),
        1.0,
    );
    // Over the edge x = 1, z = 1 (shared by two faces, four triangles): one contact.
    check(
        &contact(&w, &Vec3::new(1.3, 0.25, 1.4)),
        0.5,
        Vec3::new(-0.3, 0.0, -0.4),
        Vec3::new(1.0, 0.25, 1.0),
        1.0,
    );
    // Off the corner (1, 1, 1): one contact.
    check(
        &contact(&w, &Vec3::new(1.1, 1.1, 1.1)),
        0.1 * 3f64.sqrt(),
        Vec3::repeat(-1.0),
        Vec3::repeat(1.0),
        1.0,
    );
    // Deeper inside than the cut-off: the nearest face still answers.
    let got = contacts(&w, &Vec3::new(0.5, 0.5, 0.4), 0.1);
    assert_eq!(got.len(), 1);
    check(&got[0], -0.4, Vec3::z(), Vec3::new(0.5, 0.5, 0.0), 1.0);
}

#[test]
fn inward_wound_mesh_is_turned_outwards() {
    let (vertices, mut triangles) = cube_mesh(Vec3::zeros(), Vec3::repeat(1.0));
    for t in &mut triangles {
        t.swap(0, 1);
    }
    let w = wall(WallShape::Mesh {
        vertices,
        triangles,
        closed: true,
    });
    check(
        &contact(&w, &Vec3::new(0.5, 0.5, 1.2)),
        0.2,
        -Vec3::z(),
        Vec3::new(0.5, 0.5, 1.0),
        1.0,
    );
    let got = contacts(&w, &Vec3::new(0.5, 0.5, 0.9), 0.2);
    assert_eq!(got.len(), 1, "{got:?}");
    check(&got[0], -0.1, -Vec3::z(), Vec3::new(0.5, 0.5, 1.0), 1.0);
    assert!(w.contains(&Vec3::repeat(0.5)));
}

#[test]
fn mesh_contains() {
    let closed = cube_wall(Vec3::zeros(), Vec3::repeat(1.0), true);
    assert!(closed.contains(&Vec3::new(0.5, 0.5, 0.5)));
    assert!(closed.contains(&Vec3::new(0.999, 0.001, 0.5)));
    assert!(closed.contains(&Vec3::new(1.0, 0.5, 0.5)));
    assert!(!closed.contains(&Vec3::new(1.001, 0.5, 0.5)));
    assert!(!closed.contains(&Vec3::new(5.0, 5.0, 5.0)));
    let open = cube_wall(Vec3::zeros(), Vec3::repeat(1.0), false);
    assert!(!open.contains(&Vec3::new(0.5, 0.5, 0.5)));
    assert_eq!(closed.aabb(), (Vec3::zeros(), Vec3::repeat(1.0)));
}

/// Floor z = 0 and wall x = 0 over [0, 1] (two quads, four triangles, open): a concave
/// corner along the y axis. The floor quad is split along its (0,0)–(1,1) diagonal.
fn l_corner() -> Wall {
    let vertices = vec![
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::new(0.0, 1.0, 1.0),
    ];
    let triangles = vec![[0, 1, 2], [0, 2, 3], [0, 3, 5], [0, 5, 4]];
    wall(WallShape::Mesh {
        vertices,
        triangles,
        closed: false,
    })
}

/// Contacts sorted by distance.
fn sorted(mut c: Vec<WallContact>) -> Vec<WallContact> {
    c.sort_by(|a, b| a.distance.total_cmp(&b.distance));
    c
}

#[test]
fn concave_corner_gives_one_contact_per_face() {
    let w = l_corner();
    let got = sorted(contacts(&w, &Vec3::new(0.3, 0.5, 0.2), 0.5));
    assert_eq!(got.len(), 2, "{got:?}");
    check(&got[0], 0.2, -Vec3::z(), Vec3::new(0.3, 0.5, 0.0), 1.0);
    check(&got[1], 0.3, -Vec3::x(), Vec3::new(0.0, 0.5, 0.2), 1.0);
    // Equidistant from both faces.
    let mut got = contacts(&w, &Vec3::new(0.1, 0.5, 0.1), 0.5);
    got.sort_by(|a, b| a.point.z.total_cmp(&b.point.z));
    assert_eq!(got.len(), 2, "{got:?}");
    check(&got[0], 0.1, -Vec3::z(), Vec3::new(0.1, 0.5, 0.0), 1.0);
    check(&got[1], 0.1, -Vec3::x(), Vec3::new(0.0, 0.5, 0.1), 1.0);
    // Both projections exactly on their quads' diagonals (x = y on the floor, y = z on the
    // wall): still one contact per face, at several scales so that rounding varies.
    for s in [0.4, 0.3, 1.0 / 3.0, 0.123_456_789, 0.7] {
        let got = sorted(contacts(&w, &Vec3::repeat(s), 1.0));
        assert_eq!(got.len(), 2, "{s}: {got:?}");
        for c in &got {
            assert!((c.distance - s).abs() < TOL, "{s}: {got:?}");
        }
        assert!((got[0].normal - got[1].normal).norm() > 1.0, "{s}: {got:?}");
    }
    // The wall beyond the cut-off: the floor alone.
    let got = contacts(&w, &Vec3::new(0.8, 0.5, 0.2), 0.5);
    assert_eq!(got.len(), 1, "{got:?}");
}

#[test]
fn shared_edges_give_one_contact() {
    let w = l_corner();
    // Exactly over the floor quad's diagonal (an edge of two coplanar triangles).
    let got = contacts(&w, &Vec3::new(0.5, 0.5, 0.2), 0.4);
    assert_eq!(got.len(), 1, "{got:?}");
    check(&got[0], 0.2, -Vec3::z(), Vec3::new(0.5, 0.5, 0.0), 1.0);
    // Next to the diagonal: the far triangle projects on the diagonal and is dropped.
    let got = contacts(&w, &Vec3::new(0.6, 0.4, 0.2), 0.4);
    assert_eq!(got.len(), 1, "{got:?}");
    check(&got[0], 0.2, -Vec3::z(), Vec3::new(0.6, 0.4, 0.0), 1.0);
    // Behind the corner (a convex edge seen from there): one contact on the edge.
    let got = contacts(&w, &Vec3::new(-0.3, 0.5, -0.4), 0.6);
    assert_eq!(got.len(), 1, "{got:?}");
    check(
        &got[0],
        0.5,
        Vec3::new(0.3, 0.0, 0.4),
        Vec3::new(0.0, 0.5, 0.0),
        1.0,
    );
    // Under the floor (open meshes are two-sided): the floor only, pushing down.
    let got = contacts(&w, &Vec3::new(0.3, 0.5, -0.2), 0.5);
    assert_eq!(got.len(), 1, "{got:?}");
    check(&got[0], 0.2, Vec3::z(), Vec3::new(0.3, 0.5, 0.0), 1.0);
}

/// The closed L-shaped prism over the polygon (0,0) (2,0) (2,1) (1,1) (1,2) (0,2),
/// z in [0, 1] (20 triangles): a reflex (concave) edge along (1, 1, z).
fn l_prism() -> Wall {
    let polygon = [
        (0.0, 0.0),
        (2.0, 0.0),
        (2.0, 1.0),
        (1.0, 1.0),
        (1.0, 2.0),
        (0.0, 2.0),
    ];
    let mut vertices: Vec<Vec3> = polygon.iter().map(|&(x, y)| Vec3::new(x, y, 0.0)).collect();
    vertices.extend(polygon.iter().map(|&(x, y)| Vec3::new(x, y, 1.0)));
    let mut triangles = Vec::new();
    for i in 1..5 {
        // Caps: a fan from (0, 0), downwards at z = 0 and upwards at z = 1.
        triangles.push([0, i + 1, i]);
        triangles.push([6, 6 + i, 6 + i + 1]);
    }
    for i in 0..6 {
        let j = (i + 1) % 6;
        triangles.push([i, j, 6 + j]);
        triangles.push([i, 6 + j, 6 + i]);
    }
    wall(WallShape::Mesh {
        vertices,
        triangles,
        closed: true,
    })
}

#[test]
fn closed_l_prism_has_two_contacts_in_its_reflex_corner() {
    let w = l_prism();
    let got = sorted(contacts(&w, &Vec3::new(1.2, 1.3, 0.5), 0.5));
    assert_eq!(got.len(), 2, "{got:?}");
    check(&got[0], 0.2, -Vec3::x(), Vec3::new(1.0, 1.3, 0.5), 2.0);
    check(&got[1], 0.3, -Vec3::y(), Vec3::new(1.2, 1.0, 0.5), 2.0);
    // Beyond the end of the y = 1 face: the convex edge (2, 1, z) is nearest, one contact.
    let got = contacts(&w, &Vec3::new(2.3, 1.4, 0.5), 0.6);
    assert_eq!(got.len(), 1, "{got:?}");
    check(
        &got[0],
        0.5,
        Vec3::new(-0.3, -0.4, 0.0),
        Vec3::new(2.0, 1.0, 0.5),
        2.0,
    );
    // Off the convex corner (2, 0, 1): one contact on the vertex.
    let got = contacts(&w, &Vec3::new(2.1, -0.1, 1.1), 0.5);
    assert_eq!(got.len(), 1, "{got:?}");
    check(
        &got[0],
        0.1 * 3f64.sqrt(),
        Vec3::new(-1.0, 1.0, -1.0),
        Vec3::new(2.0, 0.0, 1.0),
        2.0,
    );
    assert!(w.contains(&Vec3::new(1.5, 0.5, 0.5)) && w.contains(&Vec3::new(0.5, 1.5, 0.5)));
    assert!(!w.contains(&Vec3::new(1.5, 1.5, 0.5)));
}

#[test]
fn shapes_round_trip_through_json() {
    let (vertices, triangles) = cube_mesh(Vec3::zeros(), Vec3::repeat(1.0));
    for shape in [
        WallShape::Mesh {
            vertices,
            triangles,
            closed: true,
        },
        WallShape::Pillar {
            axis: 1,
            centre: [1e-6, 2e-6],
            half_width: [3e-6, 4e-6],
            from: 0.0,
            to: 5e-5,
        },
        WallShape::Plane {
            point: um(0.1, 0.2, 0.3),
            normal: Vec3::z(),
        },
    ] {
        let json = serde_json::to_string(&shape).unwrap();
        assert_eq!(
            serde_json::from_str::<WallShape>(&json).unwrap(),
            shape,
            "{json}"
        );
    }
}

#[test]
fn invalid_meshes_are_refused() {
    let (v, t) = cube_mesh(Vec3::zeros(), Vec3::repeat(1.0));
    let refuse = |vertices: Vec<Vec3>, triangles: Vec<[u32; 3]>, closed: bool, words: &str| {
        let e = Wall::new(
            "chip",
            WallShape::Mesh {
                vertices,
                triangles,
                closed,
            },
        )
        .unwrap_err();
        let message = e.to_string();
        assert!(
            message.contains("chip") && message.contains(words),
            "{message}"
        );
    };
    refuse(v.clone(), vec![], false, "no triangles");
    refuse(
        v.clone(),
        vec![[0, 1, 2], [0, 1, 9]],
        false,
        "triangle 1 refers to vertex 9",
    );
    refuse(v.clone(), vec![[0, 1, 1]], false, "degenerate");
    refuse(v.clone(), t[..10].to_vec(), true, "4 boundary edges");
    let mut flipped = t.clone();
    flipped[0].swap(0, 1);
    refuse(v.clone(), flipped, true, "wound consistently");
    let mut bad = v.clone();
    bad[3].y = f64::INFINITY;
    refuse(bad, t.clone(), true, "vertices[3]");
    // The same faces open are fine.
    assert!(
        Wall::new(
            "chip",
            WallShape::Mesh {
                vertices: v,
                triangles: t[..10].to_vec(),
                closed: false
            }
        )
        .is_ok()
    );
}

/// A closed UV sphere of radius `r` around `centre` with `2·n_lon·(n_lat - 1)` triangles.
fn uv_sphere(centre: Vec3, r: f64, n_lat: u32, n_lon: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    use std::f64::consts::PI;
    let mut vertices = vec![
        centre + Vec3::new(0.0, 0.0, r),
        centre - Vec3::new(0.0, 0.0, r),
    ];
    for i in 1..n_lat {
        let theta = PI * f64::from(i) / f64::from(n_lat);
        for j in 0..n_lon {
            let phi = 2.0 * PI * f64::from(j) / f64::from(n_lon);
            vertices.push(
                centre
                    + r * Vec3::new(
                        theta.sin() * phi.cos(),
                        theta.sin() * phi.sin(),
                        theta.cos(),
                    ),
            );
        }
    }
    let ring = |i: u32, j: u32| 2 + (i - 1) * n_lon + j % n_lon;
    let mut triangles = Vec::new();
    for j in 0..n_lon {
        triangles.push([0, ring(1, j), ring(1, j + 1)]);
        triangles.push([1, ring(n_lat - 1, j + 1), ring(n_lat - 1, j)]);
        for i in 1..n_lat - 1 {
            triangles.push([ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)]);
            triangles.push([ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)]);
        }
    }
    (vertices, triangles)
}

#[test]
fn sphere_mesh_signed_distance_matches_the_sphere() {
    // The faceted sphere lies within r·(1 - cos(π/n)) ≈ 0.2 % of r of the true one, so the
    // mesh distance must agree with |c - centre| - r within 0.3 % of r, have the same sign
    // (and `contains` the same answer) wherever the true distance exceeds that.
    let (centre, r) = (um(50.0, 50.0, 50.0), 10.0 * UM);
    let (vertices, triangles) = uv_sphere(centre, r, 50, 100);
    assert_eq!(triangles.len(), 9800);
    let w = wall(WallShape::Mesh {
        vertices,
        triangles,
        closed: true,
    });
    let slack = 3e-3 * r;
    let mut numbers = Numbers(7);
    let mut out = Vec::new();
    for _ in 0..2000 {
        let dir = Vec3::new(
            numbers.range(-1.0, 1.0),
            numbers.range(-1.0, 1.0),
            numbers.range(-1.0, 1.0),
        );
        let c = centre + dir.normalize() * r * numbers.range(0.3, 1.5);
        let exact = (c - centre).norm() - r;
        w.contacts(&c, 0.2 * r, &mut out);
        if exact.abs() > slack {
            assert_eq!(w.contains(&c), exact < 0.0, "{c:?}");
        }
        if exact < 0.2 * r - slack {
            let nearest = out
                .iter()
                .min_by(|a, b| a.distance.abs().total_cmp(&b.distance.abs()));
            let nearest = nearest.unwrap_or_else(|| panic!("no contact at {exact}"));
            assert!(
                (nearest.distance - exact).abs() < slack,
                "{} vs {exact}",
                nearest.distance
            );
            // Towards the centre on both sides: outside the wall is there, inside it pushes out.
            let radial = (centre - c).normalize();
            assert!(
                nearest.normal.dot(&radial) > 0.99,
                "{:?} vs {radial:?}",
                nearest.normal
            );
        } else if exact > 0.2 * r + slack {
            assert!(out.is_empty(), "{out:?} at {exact}");
        }
    }
}

// ---------------------------------------------------------------------------------------
// STL

/// Writes an ASCII STL of `triangles` (for the tests; `stl_io` writes binary only).
fn write_ascii_stl(path: &std::path::Path, vertices: &[Vec3], triangles: &[[u32; 3]]) {
    use std::fmt::Write;
    let mut text = String::from("solid test\n");
    for t in triangles {
        let [a, b, c] = t.map(|v| vertices[v as usize]);
        let n = (b - a).cross(&(c - a)).normalize();
        writeln!(text, "facet normal {} {} {}\n outer loop", n.x, n.y, n.z).unwrap();
        for p in [a, b, c] {
            writeln!(text, "  vertex {} {} {}", p.x, p.y, p.z).unwrap();
        }
        writeln!(text, " endloop\nendfacet").unwrap();
    }
    text.push_str("endsolid test\n");
    std::fs::write(path, text).unwrap();
}

/// Writes a binary STL of `triangles` through `stl_io`.
fn write_binary_stl(path: &std::path::Path, vertices: &[Vec3], triangles: &[[u32; 3]]) {
    let f32s = |v: Vec3| stl_io::Vector::new([v.x as f32, v.y as f32, v.z as f32]);
    let mesh: Vec<stl_io::Triangle> = triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| vertices[v as usize]);
            stl_io::Triangle {
                normal: f32s((b - a).cross(&(c - a)).normalize()),
                vertices: [f32s(a), f32s(b), f32s(c)],
            }
        })
        .collect();
    let mut file = std::fs::File::create(path).unwrap();
    stl_io::write_stl(&mut file, mesh.iter()).unwrap();
}

/// A fresh path in the temporary directory.
fn temp_path(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("colloidem-walls-{}-{name}", std::process::id()))
}

#[test]
fn stl_round_trip_ascii_and_binary_with_scale() {
    // A box in µm, [10, 20] × [20, 40] × [30, 60] (exact in f32), read back in metres.
    let (lo, hi) = (Vec3::new(10.0, 20.0, 30.0), Vec3::new(20.0, 40.0, 60.0));
    let (vertices, triangles) = cube_mesh(lo, hi);
    let solid = test_box();
    for (kind, write) in [
        ("ascii", write_ascii_stl as fn(&_, &_, &_)),
        ("binary", write_binary_stl),
    ] {
        let path = temp_path(&format!("{kind}.stl"));
        write(&path, &vertices, &triangles);
        let shape = load_stl(&path, 1e-6, true).unwrap();
        std::fs::remove_file(&path).unwrap();
        let WallShape::Mesh {
            vertices: v,
            triangles: t,
            closed,
        } = &shape
        else {
            panic!("{shape:?}");
        };
        assert!(*closed, "{kind}");
        assert_eq!((v.len(), t.len()), (8, 12), "{kind}");
        for p in v {
            assert!(
                (0..3).all(|k| p[k] == lo[k] * 1e-6 || p[k] == hi[k] * 1e-6),
                "{kind}: {p:?}"
            );
        }
        let w = Wall::new(kind, shape).unwrap();
        // Face, edge, corner, and inside with only the nearest face within reach.
        for c in [
            um(25.0, 30.0, 45.0),
            um(23.0, 44.0, 45.0),
            um(8.0, 18.0, 28.0),
            um(12.0, 30.0, 45.0),
        ] {
            let (got, want) = (contacts(&w, &c, 6.0 * UM), contacts(&solid, &c, 6.0 * UM));
            assert_eq!((got.len(), want.len()), (1, 1), "{kind} {c:?}: {got:?}");
            check(
                &got[0],
                want[0].distance,
                want[0].normal,
                want[0].point,
                60.0 * UM,
            );
        }
        // 0.1 nm off the x = 20 µm face, resolved to ~1e-20 m.
        let got = contacts(&w, &Vec3::new(20e-6 + 1e-10, 30e-6, 45e-6), 1e-6);
        assert_eq!(got.len(), 1, "{got:?}");
        assert!(
            (got[0].distance - 1e-10).abs() < 1e-19,
            "{kind}: {}",
            got[0].distance
        );
    }
}

#[test]
fn stl_open_mesh_and_bad_files() {
    let (vertices, triangles) = cube_mesh(Vec3::zeros(), Vec3::repeat(1.0));
    let path = temp_path("open.stl");
    write_binary_stl(&path, &vertices, &triangles[..10]);
    let message = load_stl(&path, 1.0, true).unwrap_err().to_string();
    assert!(
        message.contains("4 boundary edges") && message.contains("open.stl"),
        "{message}"
    );
    let shape = load_stl(&path, 1.0, false).unwrap();
    assert!(
        matches!(shape, WallShape::Mesh { closed: false, .. }),
        "{shape:?}"
    );
    std::fs::remove_file(&path).unwrap();

    // Inward-wound closed file: returned wound outwards.
    let path = temp_path("inward.stl");
    let inward: Vec<[u32; 3]> = triangles.iter().map(|t| [t[0], t[2], t[1]]).collect();
    write_ascii_stl(&path, &vertices, &inward);
    let shape = load_stl(&path, 1.0, true).unwrap();
    std::fs::remove_file(&path).unwrap();
    let WallShape::Mesh {
        vertices: v,
        triangles: t,
        ..
    } = &shape
    else {
        panic!()
    };
    let volume: f64 = t
        .iter()
        .map(|t| v[t[0] as usize].dot(&v[t[1] as usize].cross(&v[t[2] as usize])) / 6.0)
        .sum();
    assert!((volume - 1.0).abs() < 1e-12, "{volume}");

    // garbage, and a binary file cut short: the sizes named, not "failed to fill whole buffer"
    let path = temp_path("garbage.stl");
    std::fs::write(
        &path,
        (0..3000u32)
            .map(|k| (k * 7919 % 251) as u8)
            .collect::<Vec<_>>(),
    )
    .unwrap();
    let message = load_stl(&path, 1.0, false).unwrap_err().to_string();
    assert!(
        message.contains("not an STL file") && message.contains("3000 bytes"),
        "{message}"
    );
    write_binary_stl(&path, &vertices, &triangles);
    let full = std::fs::read(&path).unwrap();
    std::fs::write(&path, &full[..full.len() - 10]).unwrap();
    let message = load_stl(&path, 1.0, false).unwrap_err().to_string();
    assert!(
        message.contains("announces 12 triangles") && message.contains("truncated"),
        "{message}"
    );
    std::fs::remove_file(&path).unwrap();

    let path = temp_path("empty.stl");
    write_binary_stl(&path, &vertices, &[]);
    let message = load_stl(&path, 1.0, false).unwrap_err().to_string();
    assert!(message.contains("no triangles"), "{message}");
    std::fs::remove_file(&path).unwrap();

    let path = temp_path("degenerate.stl");
    write_ascii_stl(
        &path,
        &[Vec3::zeros(), Vec3::x(), Vec3::x() * 2.0],
        &[[0, 1, 2]],
    );
    let message = load_stl(&path, 1.0, false).unwrap_err().to_string();
    assert!(message.contains("degenerate"), "{message}");
    std::fs::remove_file(&path).unwrap();

    let message = load_stl(&temp_path("missing.stl"), 1.0, false).unwrap_err();
    assert!(matches!(message, crate::Error::Io { .. }), "{message:?}");
    let message = load_stl(&temp_path("missing.stl"), 0.0, false)
        .unwrap_err()
        .to_string();
    assert!(message.contains("scale"), "{message}");
}

// ---------------------------------------------------------------------------------------
// Timing (prints; no assertions on speed)

/// ns per `contacts` call over `centres`, and the mean number of contacts.
fn time_queries(w: &Wall, centres: &[Vec3], max_distance: f64) -> (f64, f64) {
    let mut out = Vec::with_capacity(8);
    let mut found = 0;
    let rounds = 20;
    let start = std::time::Instant::now();
    for _ in 0..rounds {
        for c in centres {
            w.contacts(std::hint::black_box(c), max_distance, &mut out);
            found += out.len();
        }
    }
    let n = (rounds * centres.len()) as f64;
    (start.elapsed().as_nanos() as f64 / n, found as f64 / n)
}

/// `cargo test --release -p colloidem-core --lib -- walls::tests::timing --ignored --nocapture`
#[test]
#[ignore = "timing; run with --ignored --nocapture"]
fn timing() {
    let mut numbers = Numbers(3);
    let a = 2.1 * UM;
    let max_distance = a + 0.1 * UM;
    let near = |numbers: &mut Numbers, lo: Vec3, hi: Vec3| -> Vec<Vec3> {
        (0..10_000)
            .map(|_| {
                Vec3::new(
                    numbers.range(lo.x, hi.x),
                    numbers.range(lo.y, hi.y),
                    numbers.range(lo.z, hi.z),
                )
            })
            .collect()
    };
    // Uniform directions, radii uniform in [r0, r1] around `centre`.
    let shell = |numbers: &mut Numbers, centre: Vec3, r0: f64, r1: f64| -> Vec<Vec3> {
        (0..10_000)
            .map(|_| {
                loop {
                    let d = Vec3::new(
                        numbers.range(-1.0, 1.0),
                        numbers.range(-1.0, 1.0),
                        numbers.range(-1.0, 1.0),
                    );
                    if d.norm() > 0.1 && d.norm() < 1.0 {
                        break centre + d.normalize() * numbers.range(r0, r1);
                    }
                }
            })
            .collect()
    };
    let plane = wall(WallShape::Plane {
        point: Vec3::zeros(),
        normal: Vec3::z(),
    });
    let pillar = wall(WallShape::Pillar {
        axis: 2,
        centre: [35.0 * UM, 25.0 * UM],
        half_width: [10.0 * UM, 10.0 * UM],
        from: 0.0,
        to: 50.0 * UM,
    });
    let cylinder = wall(WallShape::Cylinder {
        base: um(35.0, 25.0, 0.0),
        axis: Vec3::z(),
        radius: 10.0 * UM,
        height: 50.0 * UM,
    });
    let (centre, r) = (um(35.0, 25.0, 25.0), 20.0 * UM);
    let (vertices, triangles) = uv_sphere(centre, r, 50, 100);
    let sphere = wall(WallShape::Mesh {
        vertices,
        triangles,
        closed: true,
    });
    // An open, wavy floor of 2·70·72 = 10 080 triangles over 100 × 100 µm (1.4 µm cells).
    let (nx, ny) = (70u32, 72u32);
    let mut vertices = Vec::new();
    for j in 0..=ny {
        for i in 0..=nx {
            let (x, y) = (
                100.0 * f64::from(i) / f64::from(nx),
                100.0 * f64::from(j) / f64::from(ny),
            );
            vertices.push(um(x, y, 2.0 * (x / 10.0).sin() * (y / 13.0).cos()));
        }
    }
    let mut triangles = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let v = j * (nx + 1) + i;
            triangles.push([v, v + 1, v + nx + 2]);
            triangles.push([v, v + nx + 2, v + nx + 1]);
        }
    }
    let floor = wall(WallShape::Mesh {
        vertices,
        triangles,
        closed: false,
    });

    // 10 × 10 square pillars (20 µm wide, 50 µm tall, 30 µm pitch) as one closed mesh of
    // 1200 triangles, and particles in the passages between them.
    let (mut vertices, mut triangles) = (Vec::new(), Vec::new());
    for i in 0..10 {
        for j in 0..10 {
            let lo = um(30.0 * f64::from(i), 30.0 * f64::from(j), 0.0);
            let (v, t) = cube_mesh(lo, lo + um(20.0, 20.0, 50.0));
            let offset = vertices.len() as u32;
            vertices.extend(v);
            triangles.extend(t.iter().map(|t| t.map(|k| k + offset)));
        }
    }
    let pillars = wall(WallShape::Mesh {
        vertices,
        triangles,
        closed: true,
    });
    let passages: Vec<Vec3> = near(&mut numbers, um(0.0, 0.0, 0.0), um(290.0, 290.0, 50.0))
        .into_iter()
        .filter(|c| !pillars.contains(c))
        .collect();

    let cases: Vec<(&str, &Wall, Vec<Vec3>)> = vec![
        ("pillar array mesh 1200 tri, passages", &pillars, passages),
        (
            "plane, touching",
            &plane,
            near(&mut numbers, um(0.0, 0.0, 0.0), um(100.0, 100.0, 2.2)),
        ),
        (
            "pillar, touching",
            &pillar,
            near(&mut numbers, um(23.0, 13.0, 0.0), um(47.0, 37.0, 50.0)),
        ),
        (
            "cylinder, touching",
            &cylinder,
            near(&mut numbers, um(23.0, 13.0, 0.0), um(47.0, 37.0, 50.0)),
        ),
        (
            "sphere mesh 9800 tri, shell ±2.2 µm",
            &sphere,
            shell(&mut numbers, centre, r - max_distance, r + max_distance),
        ),
        (
            "sphere mesh 9800 tri, in bbox corners",
            &sphere,
            shell(&mut numbers, centre, 1.2 * r, 1.7 * r),
        ),
        (
            "sphere mesh 9800 tri, far outside bbox",
            &sphere,
            near(
                &mut numbers,
                um(100.0, 100.0, 100.0),
                um(150.0, 150.0, 150.0),
            ),
        ),
        (
            "sphere mesh 9800 tri, deep inside",
            &sphere,
            near(
                &mut numbers,
                centre - um(5.0, 5.0, 5.0),
                centre + um(5.0, 5.0, 5.0),
            ),
        ),
        (
            "wavy floor 10080 tri, within 4 µm",
            &floor,
            near(&mut numbers, um(5.0, 5.0, 0.0), um(95.0, 95.0, 4.0)),
        ),
        (
            "wavy floor 10080 tri, 5-20 µm above",
            &floor,
            near(&mut numbers, um(5.0, 5.0, 5.0), um(95.0, 95.0, 20.0)),
        ),
    ];
    for (label, w, centres) in cases {
        let (ns, mean) = time_queries(w, &centres, max_distance);
        println!("{label:42} {ns:8.1} ns/query, {mean:.2} contacts/query");
    }
}

/// A sphere wall: the signed distance |c − o| − R, the normal towards the centre, the
/// closest point on the surface, its box and inside test; bad radii name the wall.
#[test]
fn sphere_wall_contact_box_and_inside() {
    let o = Vec3::new(1e-4, -2e-4, 3e-4);
    let w = Wall::new(
        "collector",
        WallShape::Sphere {
            centre: o,
            radius: 150e-6,
        },
    )
    .unwrap();
    let mut out = Vec::new();
    let c = o + Vec3::new(0.0, 160e-6, 0.0);
    w.contacts(&c, 20e-6, &mut out);
    assert_eq!(out.len(), 1);
    assert!((out[0].distance - 10e-6).abs() < 1e-18);
    assert!((out[0].normal - Vec3::new(0.0, -1.0, 0.0)).norm() < 1e-15);
    assert!((out[0].point - (o + Vec3::new(0.0, 150e-6, 0.0))).norm() < 1e-18);
    w.contacts(&c, 5e-6, &mut out);
    assert!(out.is_empty());
    let inside = o + Vec3::new(100e-6, 0.0, 0.0);
    w.contacts(&inside, 0.0, &mut out);
    assert!((out[0].distance + 50e-6).abs() < 1e-18);
    assert!(w.contains(&inside) && !w.contains(&c));
    let (lo, hi) = w.aabb();
    assert!((hi - lo - Vec3::repeat(300e-6)).norm() < 1e-18);
    let bad = Wall::new(
        "collector",
        WallShape::Sphere {
            centre: o,
            radius: 0.0,
        },
    );
    assert!(bad.unwrap_err().to_string().contains("collector.radius"));
}
