//! Sphere volumes inside slabs and boxes, and the solid fraction of a region (SPEC §8,
//! "solid fraction of a clog / cake").
//!
//! # Sphere ∩ slab (exact)
//! The part of a sphere of radius r between the planes z = a and z = b (relative to the
//! centre, clipped to [−r, r]) is the difference of two spherical caps:
//! V = π [r² z − z³/3] from a to b.
//!
//! # Sphere ∩ box
//! The cross-section of the sphere at height z is a disc of radius ρ = √(r² − z²), and its
//! intersection with the box's rectangle has an exact area A(z) (inclusion–exclusion of
//! disc ∩ quadrant areas, each a sum of circular-segment integrals
//! ∫√(ρ² − x²) dx = ½ [x √(ρ² − x²) + ρ² asin(x/ρ)]). V = ∫ A(z) dz is integrated with
//! tanh–sinh quadrature on each piece between the heights where the disc's edge reaches a
//! rectangle side or corner (there A has an algebraic kink, which tanh–sinh treats as an
//! endpoint singularity). Measured against the exact half, quarter and eighth spheres and
//! against sphere ∩ slab: relative error below 1e-12.

use crate::Vec3;
use crate::domain::Domain;
use crate::error::{Check, Error, Result};
use std::f64::consts::PI;

/// Volume of the sphere of radius `r` between heights `a` < `b` measured from its centre
/// (exact; 0 when the interval misses the sphere), m³.
pub fn sphere_slab_volume(r: f64, a: f64, b: f64) -> f64 {
    let (a, b) = (a.max(-r), b.min(r));
    if b <= a {
        return 0.0;
    }
    let f = |z: f64| r * r * z - z * z * z / 3.0;
    PI * (f(b) - f(a))
}

/// ∫ from −ρ to u of √(ρ² − x²) dx, u clamped to [−ρ, ρ].
fn segment(rho: f64, u: f64) -> f64 {
    let u = u.clamp(-rho, rho);
    let s = (rho * rho - u * u).max(0.0).sqrt();
    0.5 * (u * s + rho * rho * (u / rho).clamp(-1.0, 1.0).asin()) + 0.25 * PI * rho * rho
}

/// Area of the disc of radius ρ centred at the origin within {x < a, y < b}.
fn quadrant_area(rho: f64, a: f64, b: f64) -> f64 {
    let a = a.clamp(-rho, rho);
    if b >= rho {
        return 2.0 * segment(rho, a);
    }
    if b <= -rho {
        return 0.0;
    }
    // chord half-length where the line y = b cuts the circle
    let c = (rho * rho - b * b).max(0.0).sqrt();
    // ∫ over x of the vertical extent below y = b: 2√ outside |x| < c when b > 0 (0 when
    // b < 0), b + √ inside
    let span = |u: f64, v: f64| (u, v.max(u));
    let (u1, v1) = span(-rho, a.min(-c));
    let (u2, v2) = span(-c, a.min(c));
    let (u3, v3) = span(c, a);
    let outer = |u: f64, v: f64| {
        if b > 0.0 {
            2.0 * (segment(rho, v) - segment(rho, u))
        } else {
            0.0
        }
    };
    outer(u1, v1) + b * (v2 - u2) + segment(rho, v2) - segment(rho, u2) + outer(u3, v3)
}

/// Exact area of the disc of radius ρ centred at the origin within [x0, x1] × [y0, y1].
pub fn disc_rectangle_area(rho: f64, x: [f64; 2], y: [f64; 2]) -> f64 {
    if rho <= 0.0 || x[1] <= x[0] || y[1] <= y[0] {
        return 0.0;
    }
    let q = |a, b| quadrant_area(rho, a, b);
    (q(x[1], y[1]) - q(x[0], y[1]) - q(x[1], y[0]) + q(x[0], y[0])).max(0.0)
}

/// Nodes (abscissa complement 1 − |x|, weight) of tanh–sinh quadrature on [−1, 1] with
/// step h = 1/16 up to t = 3.5 (weights below 1e-30 beyond).
fn tanh_sinh_nodes() -> &'static [(f64, f64, f64)] {
    static NODES: std::sync::OnceLock<Vec<(f64, f64, f64)>> = std::sync::OnceLock::new();
    NODES.get_or_init(|| {
        let h = 1.0 / 16.0;
        (-56i32..=56)
            .map(|k| {
                let t = k as f64 * h;
                let u = 0.5 * PI * t.sinh();
                let x = u.tanh();
                // 1 − |x| without cancellation
                let comp = 2.0 / ((2.0 * u.abs()).exp() + 1.0);
                let w = h * 0.5 * PI * t.cosh() / (u.cosh() * u.cosh());
                (x, comp, w)
            })
            .collect()
    })
}

/// ∫ f over [p, q] by tanh–sinh quadrature (nodes never touch the ends).
fn tanh_sinh(p: f64, q: f64, f: impl Fn(f64) -> f64) -> f64 {
    let (mid, half) = (0.5 * (p + q), 0.5 * (q - p));
    tanh_sinh_nodes()
        .iter()
        .map(|&(x, comp, w)| {
            let z = if x < 0.0 {
                p + half * comp
            } else {
                q - half * comp
            };
            let z = if x == 0.0 { mid } else { z };
            w * f(z)
        })
        .sum::<f64>()
        * half
}

/// Volume of the sphere (centre `c`, radius `r`) inside the box [lo, hi], m³ (method in
/// the module documentation).
pub fn sphere_box_volume(c: &Vec3, r: f64, lo: &Vec3, hi: &Vec3) -> f64 {
    if (0..3).any(|k| c[k] + r <= lo[k] || c[k] - r >= hi[k]) {
        return 0.0;
    }
    if (0..3).all(|k| c[k] - r >= lo[k] && c[k] + r <= hi[k]) {
        return 4.0 / 3.0 * PI * r.powi(3);
    }
    let x = [lo.x - c.x, hi.x - c.x];
    let y = [lo.y - c.y, hi.y - c.y];
    let (z0, z1) = ((lo.z - c.z).max(-r), (hi.z - c.z).min(r));
    // heights where the cross-section's edge meets a side or a corner of the rectangle
    let mut cuts = vec![z0, z1];
    let mut edge = |e: f64| {
        if e.abs() < r {
            let z = (r * r - e * e).sqrt();
            for z in [-z, z] {
                if z > z0 && z < z1 {
                    cuts.push(z);
                }
            }
        }
    };
    for &ex in &x {
        edge(ex);
        for &ey in &y {
            edge(ey);
            edge(ex.hypot(ey));
        }
    }
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    let area = |z: f64| disc_rectangle_area((r * r - z * z).max(0.0).sqrt(), x, y);
    cuts.windows(2)
        .filter(|w| w[1] > w[0])
        .map(|w| tanh_sinh(w[0], w[1], area))
        .sum()
}

/// How [`solid_fraction`] integrated the spheres.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VolumeMethod {
    /// The region spans the periodic cross-section of the box on the two axes other than
    /// this one: exact sphere–slab volumes along it.
    Slab(usize),
    /// Sphere–box volumes (exact cross-section areas, tanh–sinh in height).
    Box,
}

/// Solid fraction of the box region [lo, hi]: Σ V(sphere ∩ region) / V(region). With a
/// `domain`, spheres are imaged across its periodic faces. When the region spans the
/// whole periodic length of two axes, the exact slab volumes along the third are used.
pub fn solid_fraction(
    positions: &[Vec3],
    radii: &[f64],
    lo: &Vec3,
    hi: &Vec3,
    domain: Option<&Domain>,
) -> Result<(f64, VolumeMethod)> {
    if radii.len() != positions.len() {
        return Err(Error::Invalid {
            parameter: "radii".into(),
            reason: format!("{} radii for {} positions", radii.len(), positions.len()),
        });
    }
    for k in 0..3 {
        Check::new(&format!("lo[{k}]"), "m", lo[k]).finite()?;
        Check::new(&format!("hi[{k}]"), "m", hi[k]).finite()?;
        if hi[k] <= lo[k] {
            return Err(Error::Invalid {
                parameter: "region".into(),
                reason: format!(
                    "axis {k}: need lo < hi (m), got lo = {:e}, hi = {:e}",
                    lo[k], hi[k]
                ),
            });
        }
    }
    let spans = |k: usize| {
        domain.is_some_and(|d| {
            d.periodic[k]
                && lo[k] <= d.lo[k]
                && hi[k] >= d.hi[k]
                && hi[k] - lo[k] <= d.hi[k] - d.lo[k]
        })
    };
    let method = (0..3)
        .find(|&k| spans((k + 1) % 3) && spans((k + 2) % 3))
        .map_or(VolumeMethod::Box, VolumeMethod::Slab);
    let mut solid = 0.0;
    for (i, (c, &r)) in positions.iter().zip(radii).enumerate() {
        Check::new(&format!("radii[{i}]"), "m", r).positive()?;
        for k in 0..3 {
            Check::new(&format!("positions[{i}][{k}]"), "m", c[k]).finite()?;
        }
        match method {
            VolumeMethod::Slab(k) => {
                for shift in images(domain, k) {
                    let z = c[k] + shift;
                    solid += sphere_slab_volume(r, lo[k] - z, hi[k] - z);
                }
            }
            VolumeMethod::Box => {
                for sx in images(domain, 0) {
                    for sy in images(domain, 1) {
                        for sz in images(domain, 2) {
                            let ci = c + Vec3::new(sx, sy, sz);
                            solid += sphere_box_volume(&ci, r, lo, hi);
                        }
                    }
                }
            }
        }
    }
    let volume: f64 = (0..3).map(|k| hi[k] - lo[k]).product();
    Ok((solid / volume, method))
}

/// Image shifts along axis `k`: 0, and ±L on a periodic axis.
fn images(domain: Option<&Domain>, k: usize) -> Vec<f64> {
    match domain {
        Some(d) if d.periodic[k] => {
            let l = d.hi[k] - d.lo[k];
            vec![-l, 0.0, l]
        }
        _ => vec![0.0],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const V: f64 = 4.0 / 3.0 * PI;

    #[test]
    fn caps_and_slabs() {
        assert!((sphere_slab_volume(1.0, -2.0, 2.0) - V).abs() < 1e-15);
        assert!((sphere_slab_volume(1.0, 0.0, 5.0) - V / 2.0).abs() < 1e-15);
        // cap of height h: π h² (3r − h)/3
        let h = 0.3;
        let cap = PI * h * h * (3.0 - h) / 3.0;
        assert!((sphere_slab_volume(1.0, 1.0 - h, 1.0) - cap).abs() < 1e-15);
        assert_eq!(sphere_slab_volume(1.0, 1.5, 2.0), 0.0);
    }

    #[test]
    fn disc_rectangle_known_areas() {
        let big = [-5.0, 5.0];
        assert!((disc_rectangle_area(1.0, big, big) - PI).abs() < 1e-14);
        assert!((disc_rectangle_area(1.0, [0.0, 5.0], big) - PI / 2.0).abs() < 1e-14);
        assert!((disc_rectangle_area(1.0, [0.0, 5.0], [0.0, 5.0]) - PI / 4.0).abs() < 1e-14);
        // a square inscribed in the disc
        let s = 1.0 / 2f64.sqrt();
        assert!((disc_rectangle_area(1.0, [-s, s], [-s, s]) - 2.0).abs() < 1e-14);
        // segment cut by x > 0.5: r² acos(d) − d √(1 − d²)
        let seg = (0.5f64).acos() - 0.5 * (0.75f64).sqrt();
        assert!((disc_rectangle_area(1.0, [0.5, 5.0], big) - seg).abs() < 1e-14);
        assert!((disc_rectangle_area(1.0, [-5.0, -0.5], big) - seg).abs() < 1e-14);
        assert!((disc_rectangle_area(1.0, big, [-5.0, -0.5]) - seg).abs() < 1e-14);
    }

    /// Whole, half (face), quarter (edge) and eighth (corner) spheres; a box that is a
    /// slab; additivity of two halves of an arbitrary box. Tolerance 1e-12 relative: the
    /// quadrature's accuracy (module documentation).
    #[test]
    fn sphere_box_known_volumes() {
        let c = Vec3::new(0.3, -0.2, 0.7);
        let r: f64 = 1.3;
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        let far = 10.0;
        let lo = |x: f64, y: f64, z: f64| c + Vec3::new(x, y, z);
        let v = V * r.powi(3);
        let whole = sphere_box_volume(&c, r, &lo(-far, -far, -far), &lo(far, far, far));
        assert!(rel(whole, v) < 1e-15);
        let half = sphere_box_volume(&c, r, &lo(0.0, -far, -far), &lo(far, far, far));
        assert!(rel(half, v / 2.0) < 1e-12, "{half} {}", v / 2.0);
        let quarter = sphere_box_volume(&c, r, &lo(0.0, 0.0, -far), &lo(far, far, far));
        assert!(rel(quarter, v / 4.0) < 1e-12, "{quarter}");
        let eighth = sphere_box_volume(&c, r, &lo(-far, 0.0, 0.0), &lo(0.0, far, far));
        assert!(rel(eighth, v / 8.0) < 1e-12, "{eighth}");
        let slab = sphere_box_volume(&c, r, &lo(-far, -far, -0.4), &lo(far, far, 0.9));
        assert!(rel(slab, sphere_slab_volume(r, -0.4, 0.9)) < 1e-12);
        let slab_x = sphere_box_volume(&c, r, &lo(-0.4, -far, -far), &lo(0.9, far, far));
        assert!(rel(slab_x, sphere_slab_volume(r, -0.4, 0.9)) < 1e-12);
        let (a, b) = (lo(-0.9, -0.5, -1.1), lo(0.8, 0.6, 0.4));
        let m = lo(-0.9, -0.5, -0.2);
        let split = sphere_box_volume(&c, r, &a, &Vec3::new(b.x, b.y, m.z))
            + sphere_box_volume(&c, r, &m, &b);
        let all = sphere_box_volume(&c, r, &a, &b);
        assert!(rel(split, all) < 1e-12, "{split} {all}");
        assert!(all > 0.0 && all < v);
    }

    #[test]
    fn solid_fraction_slab_and_box_agree_with_images() {
        let d = Domain::new(
            Vec3::zeros(),
            Vec3::new(4.0, 4.0, 10.0),
            [true, true, false],
        )
        .unwrap();
        // one sphere straddling the periodic x face
        let x = [Vec3::new(0.2, 2.0, 5.0)];
        let r = [1.0];
        let (lo, hi) = (Vec3::new(0.0, 0.0, 4.5), Vec3::new(4.0, 4.0, 6.0));
        let (slab, m) = solid_fraction(&x, &r, &lo, &hi, Some(&d)).unwrap();
        assert_eq!(m, VolumeMethod::Slab(2));
        let expected = sphere_slab_volume(1.0, -0.5, 1.0) / 24.0;
        assert!((slab / expected - 1.0).abs() < 1e-14);
        // the same region split in two boxes along x (the box method, imaged)
        let (a, ma) = solid_fraction(&x, &r, &lo, &Vec3::new(1.0, 4.0, 6.0), Some(&d)).unwrap();
        let (b, _) = solid_fraction(&x, &r, &Vec3::new(1.0, 0.0, 4.5), &hi, Some(&d)).unwrap();
        assert_eq!(ma, VolumeMethod::Box);
        assert!(((a * 6.0 + b * 18.0) / 24.0 / expected - 1.0).abs() < 1e-12);
        let e = solid_fraction(&x, &r, &hi, &lo, None).unwrap_err();
        assert!(e.to_string().contains("region"));
    }
}
