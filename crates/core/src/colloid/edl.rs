//! Electric double layer in the linear superposition approximation, SPEC §2.3.
//!
//! With κ = 1/(Debye length), t = tanh(eψ/(4kT)) and the reduced effective potentials
//! Y_s = 8t/(1 + √(1 − (2κa+1)/(κa+1)² t²)) of a sphere (Ohshima) and Y_p = 4t of a plate:
//! - sphere–sphere: W = 4π ε0 εr (a1a2/(a1+a2)) (kT/e)² Y_1 Y_2 exp(−κD)
//!   (equal spheres 2π ε0 εr a (kT/e)² Y² exp(−κD), SPEC corrected);
//! - sphere–plate: W = 4π ε0 εr a (kT/e)² Y_s Y_p exp(−κD);
//!
//! and F = −dW/dD = κW. Like charges repel.

use std::f64::consts::PI;

use super::{PairGeometry, SurfaceForce};
use crate::error::{Check, Result};
use crate::units::{BOLTZMANN, ELEMENTARY_CHARGE, VACUUM_PERMITTIVITY};

/// t = tanh(eψ/(4kT)) of potential `psi` (V) at `temperature` (K).
fn reduced_tanh(psi: f64, temperature: f64) -> f64 {
    (ELEMENTARY_CHARGE * psi / (4.0 * BOLTZMANN * temperature)).tanh()
}

/// Ohshima's reduced effective surface potential of a sphere,
/// Y_s = 8t/(1 + √(1 − (2κa+1)/(κa+1)² t²)), t = tanh(eψ/(4kT)) (dimensionless);
/// `psi` V, `kappa` 1/m, `a` m, `temperature` K. Tends to the plate value 4t for κa → ∞
/// and to eψ/kT for small ψ.
pub fn ohshima_sphere(psi: f64, kappa: f64, a: f64, temperature: f64) -> f64 {
    let t = reduced_tanh(psi, temperature);
    let ka = kappa * a;
    let curvature = (2.0 * ka + 1.0) / ((ka + 1.0) * (ka + 1.0));
    8.0 * t / (1.0 + (1.0 - curvature * t * t).sqrt())
}

/// Reduced effective potential of a plate, Y_p = 4 tanh(eψ/(4kT)); `psi` V, `temperature` K.
pub fn plate_reduced(psi: f64, temperature: f64) -> f64 {
    4.0 * reduced_tanh(psi, temperature)
}

/// Double-layer repulsion (or attraction, for unlike charges) of a pair at constant
/// surface potential, in the linear superposition approximation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DoubleLayer {
    /// W at contact, 4π ε0 εr R (kT/e)² Y_1 Y_2, J.
    amplitude: f64,
    /// Inverse Debye length κ, 1/m.
    kappa: f64,
}

impl DoubleLayer {
    /// `psi1`: surface potential of the (first) sphere, `psi2`: of the second sphere or
    /// the plate (V, finite); `debye_length` κ⁻¹ (> 0 m); `relative_permittivity` εr of
    /// the medium (> 0); `temperature` (> 0 K).
    pub fn new(
        psi1: f64,
        psi2: f64,
        debye_length: f64,
        relative_permittivity: f64,
        temperature: f64,
        geometry: PairGeometry,
    ) -> Result<Self> {
        let psi1 = Check::new("surface potential of the particle", "V", psi1).finite()?;
        let psi2 = Check::new(
            "surface potential of the second particle or wall",
            "V",
            psi2,
        )
        .finite()?;
        let kappa = 1.0 / Check::new("Debye length", "m", debye_length).positive()?;
        let eps = Check::new("relative permittivity", "1", relative_permittivity).positive()?;
        let t = Check::new("temperature", "K", temperature).positive()?;
        let (y1, y2) = match geometry {
            PairGeometry::SphereSphere { a1, a2 } => (
                ohshima_sphere(psi1, kappa, a1, t),
                ohshima_sphere(psi2, kappa, a2, t),
            ),
            PairGeometry::SpherePlate { a } => {
                (ohshima_sphere(psi1, kappa, a, t), plate_reduced(psi2, t))
            }
        };
        let kt_e = BOLTZMANN * t / ELEMENTARY_CHARGE;
        let amplitude = 4.0
            * PI
            * VACUUM_PERMITTIVITY
            * eps
            * geometry.effective_radius()
            * kt_e
            * kt_e
            * y1
            * y2;
        Ok(Self { amplitude, kappa })
    }

    /// Energy at contact (D = 0), J.
    pub fn amplitude(&self) -> f64 {
        self.amplitude
    }

    /// Inverse Debye length κ, 1/m.
    pub fn kappa(&self) -> f64 {
        self.kappa
    }
}

impl SurfaceForce for DoubleLayer {
    fn energy(&self, d: f64) -> f64 {
        self.amplitude * (-self.kappa * d).exp()
    }

    fn force(&self, d: f64) -> f64 {
        self.kappa * self.energy(d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const T: f64 = 298.15;

    fn pp(a1: f64, a2: f64) -> PairGeometry {
        PairGeometry::sphere_sphere(a1, a2).unwrap()
    }

    fn pw(a: f64) -> PairGeometry {
        PairGeometry::sphere_plate(a).unwrap()
    }

    #[test]
    fn ohshima_hand_value() {
        // 298.15 K: kT/e = 25.692579 mV; ψ = −37 mV: eψ/4kT = −0.360021, t = −0.34523706;
        // κa = 10: (2κa+1)/(κa+1)² = 21/121, √(1 − 0.173554·0.119189) = 0.9896058,
        // Y_s = 8t/1.9896058 = −1.3881645 (30-digit mpmath: −1.38816450030240).
        // Tolerance 1e-13: double rounding of a few operations.
        assert_relative_eq!(
            ohshima_sphere(-0.037, 1.0, 10.0, T),
            -1.388_164_500_302_40,
            max_relative = 1e-13
        );
        assert_relative_eq!(
            plate_reduced(-0.037, T),
            -1.380_948_222_996_478,
            max_relative = 1e-13
        );
    }

    #[test]
    fn ohshima_limits() {
        let psi = -0.05;
        // κa → ∞: Y_s = 4t (1 + t²/(2κa) + …); at κa = 1e8 the deviation is ~1e-9.
        let far = ohshima_sphere(psi, 1e9, 0.1, T);
        assert_relative_eq!(far, plate_reduced(psi, T), max_relative = 1e-8);
        // Curvature raises |Y_s| above the plate value: at κa = 1 by t²·3/16-ish, > 1 %.
        assert!(ohshima_sphere(psi, 1e9, 1e-9, T).abs() > 1.01 * plate_reduced(psi, T).abs());
        // Small ψ: Y_s → 4t → eψ/kT, the linear (Debye–Hückel) limit; at ψ = 10 µV the
        // relative corrections are O((eψ/4kT)²) ≈ 1e-8 (tanh) and O(t²) (curvature).
        let psi = 1e-5;
        let linear = ELEMENTARY_CHARGE * psi / (BOLTZMANN * T);
        assert_relative_eq!(
            ohshima_sphere(psi, 1e8, 1e-6, T),
            linear,
            max_relative = 1e-7
        );
        assert_relative_eq!(plate_reduced(psi, T), linear, max_relative = 1e-7);
    }

    #[test]
    fn sphere_sphere_hand_value() {
        // a1 = 1 µm, a2 = 2 µm, ψ1 = −25 mV, ψ2 = −40 mV, κ⁻¹ = 10 nm, εr = 78.5, 298.15 K,
        // D = 5 nm: Y1 = −0.95456145, Y2 = −1.48324749,
        // W = 4π ε0 εr (2/3 µm) (kT/e)² Y1 Y2 e^{−0.5} = 3.3008262787399e-18 J (mpmath),
        // F = κW = 3.3008262787399e-10 N. Tolerance 1e-12.
        let l = DoubleLayer::new(-0.025, -0.040, 1e-8, 78.5, T, pp(1e-6, 2e-6)).unwrap();
        assert_relative_eq!(
            l.energy(5e-9),
            3.300_826_278_739_9e-18,
            max_relative = 1e-12
        );
        assert_relative_eq!(l.force(5e-9), 3.300_826_278_739_9e-10, max_relative = 1e-12);
    }

    #[test]
    fn sphere_plate_hand_value() {
        // a = 2.1 µm, ψ_s = −37 mV, ψ_p = −23 mV, otherwise as above:
        // W = 8.9324062551452e-18 J (mpmath). Tolerance 1e-12.
        let l = DoubleLayer::new(-0.037, -0.023, 1e-8, 78.5, T, pw(2.1e-6)).unwrap();
        assert_relative_eq!(
            l.energy(5e-9),
            8.932_406_255_145_2e-18,
            max_relative = 1e-12
        );
    }

    #[test]
    fn equal_spheres_carry_two_pi() {
        let a = 2.1e-6;
        let l = DoubleLayer::new(-0.037, -0.037, 0.96e-9, 80.0, T, pp(a, a)).unwrap();
        let y = ohshima_sphere(-0.037, 1.0 / 0.96e-9, a, T);
        let kt_e = BOLTZMANN * T / ELEMENTARY_CHARGE;
        let expected = 2.0 * PI * VACUUM_PERMITTIVITY * 80.0 * a * kt_e * kt_e * y * y;
        assert_relative_eq!(l.amplitude(), expected, max_relative = 1e-14);
    }

    #[test]
    fn force_is_minus_energy_gradient() {
        for g in [pp(1e-6, 2e-6), pw(2.1e-6)] {
            let l = DoubleLayer::new(-0.03, 0.02, 3e-9, 78.5, T, g).unwrap();
            for d in [0.2e-9, 3e-9, 2e-8] {
                let h = 1e-4 * d;
                let numeric = -(l.energy(d + h) - l.energy(d - h)) / (2.0 * h);
                assert_relative_eq!(l.force(d), numeric, max_relative = 1e-6);
            }
            // Unlike charges attract.
            assert!(l.force(1e-9) < 0.0);
        }
    }

    #[test]
    fn symmetric_in_the_order_of_the_spheres() {
        let l12 = DoubleLayer::new(-0.025, -0.040, 1e-8, 78.5, T, pp(1e-6, 2e-6)).unwrap();
        let l21 = DoubleLayer::new(-0.040, -0.025, 1e-8, 78.5, T, pp(2e-6, 1e-6)).unwrap();
        assert_relative_eq!(l12.energy(3e-9), l21.energy(3e-9), max_relative = 1e-15);
        assert_relative_eq!(l12.force(3e-9), l21.force(3e-9), max_relative = 1e-15);
    }

    #[test]
    fn invalid_inputs_name_the_parameter() {
        let g = pw(1e-6);
        let cases = [
            (
                DoubleLayer::new(-0.03, 0.0, 0.0, 78.5, T, g),
                "Debye length",
            ),
            (
                DoubleLayer::new(-0.03, 0.0, 1e-9, -1.0, T, g),
                "relative permittivity",
            ),
            (
                DoubleLayer::new(-0.03, 0.0, 1e-9, 78.5, 0.0, g),
                "temperature",
            ),
            (
                DoubleLayer::new(f64::INFINITY, 0.0, 1e-9, 78.5, T, g),
                "surface potential of the particle",
            ),
            (
                DoubleLayer::new(0.0, f64::NAN, 1e-9, 78.5, T, g),
                "second particle or wall",
            ),
        ];
        for (r, name) in cases {
            let msg = r.unwrap_err().to_string();
            assert!(msg.contains(name), "{msg}");
        }
    }
}
