//! Happel's sphere-in-cell flow (Happel 1958): creeping flow past a spherical collector of
//! radius a_c inside a concentric fluid shell of radius b = a_c/γ, γ = (1 − ε)^{1/3}, that
//! stands for a packed bed of porosity ε. In collector units r̃ = r/a_c, with θ the angle
//! from the approach direction ê and U the approach (superficial) speed, the Stokes stream
//! function is (Rajagopalan & Tien 1976, eq. 2; Tufenkji & Elimelech 2004)
//!
//! ```text
//! ψ = ½ U a_c² sin²θ f(r̃),   f = K₁/r̃ + K₂ r̃ + K₃ r̃² + K₄ r̃⁴,
//! K₁ = 1/w, K₂ = −(3 + 2γ⁵)/w, K₃ = (2 + 3γ⁵)/w, K₄ = −γ⁵/w,   w = 2 − 3γ + 3γ⁵ − 2γ⁶,
//! ```
//!
//! the solution of E⁴ψ = 0 with no slip on the collector (f(1) = f′(1) = 0), the radial
//! velocity of the approach flow on the cell surface (u_r = U cos θ at r̃ = 1/γ, i.e.
//! f(1/γ) = 1/γ²) and Happel's free surface there (zero tangential stress τ_rθ, i.e.
//! f″ − 2f′/r̃ + 2f/r̃² = 0; the zero-vorticity condition instead gives Kuwabara's cell).
//! Near the collector f ≈ (3/2) A_s (r̃ − 1)², A_s = 2(1 − γ⁵)/w (Happel's porosity
//! parameter of the correlations).
//!
//! With u_r = (1/(r² sin θ)) ∂ψ/∂θ and u_θ = −(1/(r sin θ)) ∂ψ/∂r the Cartesian velocity
//! and the vorticity ω_φ = −E²ψ/(r sin θ) are, with r̂ the unit vector from the centre,
//!
//! ```text
//! u = U [ (f/r̃²) cos θ r̂ − (f′/(2r̃)) (cos θ r̂ − ê) ],
//! ω = −(U/(2 a_c r̃)) (f″ − 2f/r̃²) ê × r̂,
//! ```
//!
//! both free of 1/sin θ on the axis. Model choices: u = 0 inside the collector; beyond the
//! cell (r > b) the approach flow U ê continues unchanged (its radial part matches the
//! cell's, its tangential part does not: particles are meant to enter through the cell
//! surface, as in the trajectory analyses).

use crate::Vec3;

/// The coefficients (K₁, K₂, K₃, K₄) of Happel's stream function for γ = (1 − ε)^{1/3}.
pub fn coefficients(gamma: f64) -> [f64; 4] {
    let g5 = gamma.powi(5);
    let w = 2.0 - 3.0 * gamma + 3.0 * g5 - 2.0 * gamma * g5;
    [
        1.0 / w,
        -(3.0 + 2.0 * g5) / w,
        (2.0 + 3.0 * g5) / w,
        -g5 / w,
    ]
}

/// Happel's porosity parameter A_s = 2(1 − γ⁵)/w (Rajagopalan & Tien 1976).
pub fn porosity_parameter(porosity: f64) -> f64 {
    let gamma = (1.0 - porosity).cbrt();
    let g5 = gamma.powi(5);
    2.0 * (1.0 - g5) / (2.0 - 3.0 * gamma + 3.0 * g5 - 2.0 * gamma * g5)
}

/// f(r̃), f′(r̃) and f″(r̃) of the stream function.
fn radial(k: &[f64; 4], r: f64) -> (f64, f64, f64) {
    let [k1, k2, k3, k4] = *k;
    let r2 = r * r;
    (
        k1 / r + k2 * r + k3 * r2 + k4 * r2 * r2,
        -k1 / r2 + k2 + 2.0 * k3 * r + 4.0 * k4 * r2 * r,
        2.0 * k1 / (r2 * r) + 2.0 * k3 + 12.0 * k4 * r2,
    )
}

/// The cell's geometry, what [`velocity`] and [`vorticity`] need.
pub struct Cell<'a> {
    /// Collector centre, m.
    pub centre: &'a Vec3,
    /// Collector radius a_c, m.
    pub radius: f64,
    /// Bed porosity ε (0 < ε < 1).
    pub porosity: f64,
    /// Approach velocity U ê, m/s.
    pub velocity: &'a Vec3,
}

impl Cell<'_> {
    /// (r̃, r̂, γ, U, ê) at `x`, or None at the centre or for zero approach velocity.
    fn local(&self, x: &Vec3) -> Option<(f64, Vec3, f64, f64, Vec3)> {
        let d = x - self.centre;
        let r = d.norm();
        let speed = self.velocity.norm();
        if r == 0.0 || speed == 0.0 {
            return None;
        }
        let gamma = (1.0 - self.porosity).cbrt();
        Some((r / self.radius, d / r, gamma, speed, self.velocity / speed))
    }

    /// Fluid velocity at `x`, m/s.
    pub fn velocity(&self, x: &Vec3) -> Vec3 {
        let Some((r, n, gamma, speed, e)) = self.local(x) else {
            return Vec3::zeros();
        };
        if r <= 1.0 {
            return Vec3::zeros();
        }
        if r * gamma > 1.0 {
            return *self.velocity;
        }
        let (f, df, _) = radial(&coefficients(gamma), r);
        let cos = n.dot(&e);
        speed * ((f / (r * r)) * cos * n - (df / (2.0 * r)) * (cos * n - e))
    }

    /// Vorticity ∇×u at `x`, 1/s (zero inside the collector and beyond the cell).
    pub fn vorticity(&self, x: &Vec3) -> Vec3 {
        let Some((r, n, gamma, speed, e)) = self.local(x) else {
            return Vec3::zeros();
        };
        if r <= 1.0 || r * gamma > 1.0 {
            return Vec3::zeros();
        }
        let (f, _, d2f) = radial(&coefficients(gamma), r);
        -(speed / (2.0 * self.radius * r)) * (d2f - 2.0 * f / (r * r)) * e.cross(&n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: f64 = 150e-6;
    const EPS: f64 = 0.4;

    fn cell_at<'a>(c: &'a Vec3, u: &'a Vec3) -> Cell<'a> {
        Cell {
            centre: c,
            radius: A,
            porosity: EPS,
            velocity: u,
        }
    }

    /// Gradient ∂u_i/∂x_j by central differences of step h (m).
    fn gradient(cell: &Cell<'_>, x: &Vec3, h: f64) -> [Vec3; 3] {
        let mut g = [Vec3::zeros(); 3]; // g[j] = ∂u/∂x_j
        for (j, gj) in g.iter_mut().enumerate() {
            let dx = Vec3::ith(j, h);
            *gj = (cell.velocity(&(x + dx)) - cell.velocity(&(x - dx))) / (2.0 * h);
        }
        g
    }

    /// Points on a sphere of radius `r` around `c` at polar angles from `e`, off the
    /// coordinate planes.
    fn points(c: &Vec3, e: &Vec3, r: f64) -> Vec<(Vec3, f64)> {
        let a = e.cross(&Vec3::new(0.3, -0.5, 0.8)).normalize();
        let b = e.cross(&a);
        [0.05, 0.4, 1.0, std::f64::consts::FRAC_PI_2, 2.2, 3.0]
            .iter()
            .map(|&t: &f64| {
                let n = t.cos() * e + t.sin() * (0.6 * a + 0.8 * b);
                (c + r * n, t)
            })
            .collect()
    }

    /// The K's solve the four boundary conditions (hand-derived conditions on f; the
    /// closed forms are those of Rajagopalan & Tien 1976), and A_s = f″(1)/3 = 37.979
    /// at ε = 0.4 (2(1 − γ⁵)/w evaluated by hand: γ = 0.843433, γ⁵ = 0.426827,
    /// w = 0.030186).
    #[test]
    fn coefficients_meet_happels_conditions() {
        let gamma = (1.0f64 - EPS).cbrt();
        let k = coefficients(gamma);
        let (f1, df1, d2f1) = radial(&k, 1.0);
        assert!(f1.abs() < 1e-12 && df1.abs() < 1e-12, "{f1} {df1}");
        let rb = 1.0 / gamma;
        let (fb, dfb, d2fb) = radial(&k, rb);
        assert!((fb * gamma * gamma - 1.0).abs() < 1e-12, "{fb}");
        let stress = d2fb - 2.0 * dfb / rb + 2.0 * fb / (rb * rb);
        assert!(stress.abs() < 1e-11 * d2fb.abs().max(1.0), "{stress}");
        let a_s = porosity_parameter(EPS);
        assert!((a_s - 37.979).abs() < 2e-3, "{a_s}");
        assert!((d2f1 / 3.0 - a_s).abs() < 1e-9 * a_s);
    }

    /// No slip on the collector: |u| ≤ 1e-12 U at r = a_c (and zero inside).
    #[test]
    fn no_slip_on_the_collector() {
        let (c, u) = (
            Vec3::new(1e-4, -2e-4, 3e-4),
            Vec3::new(0.0, 0.0, 4.0 / 86400.0),
        );
        let cell = cell_at(&c, &u);
        for (x, _) in points(&c, &Vec3::z(), A * (1.0 + 1e-12)) {
            assert!(cell.velocity(&x).norm() < 1e-10 * u.norm(), "{x}");
        }
        assert_eq!(cell.velocity(&c), Vec3::zeros());
        assert_eq!(
            cell.velocity(&(c + Vec3::new(0.0, 0.5 * A, 0.0))),
            Vec3::zeros()
        );
    }

    /// On the cell surface r = b: u·r̂ = U cos θ (to 1e-12 U) and zero tangential stress,
    /// the strain r̂·(∇u + ∇uᵀ)·t̂ for the meridional tangent t̂ below 1e-3 U/a_c (central
    /// differences of 5e-7 a_c centred 1e-6 a_c inside b, against 21 sin θ U/a_c at
    /// r̃ = 1.1; the vorticity at b is 7.0 sin θ U/a_c, not zero as in Kuwabara's cell); an
    /// oblique approach direction checks the Cartesian frame.
    #[test]
    fn radial_velocity_and_free_surface_on_the_cell() {
        let c = Vec3::new(2e-4, 0.0, -1e-4);
        let e = Vec3::new(1.0, 2.0, -2.0) / 3.0;
        let speed = 4.0 / 86400.0;
        let u = e * speed;
        let cell = cell_at(&c, &u);
        let b = A / (1.0 - EPS).cbrt();
        let strain = |x: &Vec3, t: f64| {
            let n = (x - c).normalize();
            let tangent = (n * t.cos() - e).normalize();
            let g = gradient(&cell, x, 5e-7 * A);
            // (∇u)_ij = ∂u_j/∂x_i = g[i][j]
            let grad_dot = |p: &Vec3, q: &Vec3| (0..3).map(|i| p[i] * g[i].dot(q)).sum::<f64>();
            grad_dot(&n, &tangent) + grad_dot(&tangent, &n)
        };
        for (x, t) in points(&c, &e, b * (1.0 - 1e-14)) {
            let n = (x - c).normalize();
            let ur = cell.velocity(&x).dot(&n);
            assert!(
                (ur - speed * t.cos()).abs() < 1e-12 * speed,
                "θ = {t}: {ur}"
            );
            if t.sin() < 0.1 {
                continue;
            }
            let s = strain(&(x - n * 1e-6 * A), t);
            assert!(s.abs() < 1e-3 * speed / A, "θ = {t}: {s:e}");
            let inner = strain(&(c + n * 1.1 * A), t);
            assert!(
                inner.abs() > 5.0 * t.sin() * speed / A,
                "θ = {t}: {inner:e}"
            );
        }
        // beyond the cell: the approach flow
        assert_eq!(cell.velocity(&(c + e * 1.01 * b)), u);
    }

    /// ∇·u = 0 (central differences of 1e-5 a_c: |∇·u| < 1e-6 of the shear rate scale)
    /// and ∇×u equals the analytic vorticity (to 1e-6 of it) at points through the cell.
    #[test]
    fn divergence_free_and_vorticity_matches_the_curl() {
        let c = Vec3::zeros();
        let speed = 1e-4;
        let u = Vec3::new(-speed, 0.0, 0.0);
        let cell = cell_at(&c, &u);
        let scale = 3.0 * porosity_parameter(EPS) * speed / A;
        for r in [1.01, 1.05, 1.1, 1.17] {
            for (x, t) in points(&c, &Vec3::new(-1.0, 0.0, 0.0), r * A) {
                let g = gradient(&cell, &x, 1e-5 * A);
                let div = g[0].x + g[1].y + g[2].z;
                assert!(div.abs() < 1e-6 * scale, "r̃ = {r}, θ = {t}: {div:e}");
                let curl = Vec3::new(g[1].z - g[2].y, g[2].x - g[0].z, g[0].y - g[1].x);
                let w = cell.vorticity(&x);
                assert!(
                    (curl - w).norm() < 1e-6 * scale,
                    "r̃ = {r}, θ = {t}: {curl} vs {w}"
                );
            }
        }
    }

    /// Upstream on the axis the flow is along ê and slows towards the stagnation point;
    /// at the equator just off the surface it is tangential, along ê, with the wall shear
    /// (3/2) A_s U/a_c (u_θ = −(U/2) f′ sin θ/r̃ with f′ ≈ 3 A_s ỹ).
    #[test]
    fn stagnation_and_wall_shear() {
        let c = Vec3::zeros();
        let speed = 1e-4;
        let u = Vec3::new(0.0, speed, 0.0);
        let cell = cell_at(&c, &u);
        let up = cell.velocity(&Vec3::new(0.0, -1.1 * A, 0.0));
        assert!(up.x.abs() < 1e-20 && up.z.abs() < 1e-20 && up.y > 0.0 && up.y < speed);
        let y = 1e-4;
        let side = cell.velocity(&Vec3::new(A * (1.0 + y), 0.0, 0.0));
        let want = 1.5 * porosity_parameter(EPS) * speed * y;
        assert!((side.y - want).abs() < 2e-3 * want, "{side} vs {want:e}");
        assert!(side.x.abs() < 1e-9 * want);
    }
}
