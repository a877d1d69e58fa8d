//! Zeta potential models (SPEC §3, §4): a fixed value, or ζ(c, T) = g(c) h(T) with
//! g(c) = α1 + α2 log10(c / 1 mol L⁻¹) (mV) and h(T) = 1 + β (T − T0).

use serde::{Deserialize, Serialize};

use crate::error::{Check, Result};

/// How a surface's zeta potential (taken as its surface potential ψ ≈ ζ) is obtained.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ZetaModel {
    /// A fixed potential, V (e.g. −37 mV for PS in study 1).
    Fixed(f64),
    /// ζ = (α1 + α2 log10(c / 1 M)) (1 + β (T − T0)), in mV before conversion to V.
    LogLinear {
        /// α1, mV.
        alpha1: f64,
        /// α2, mV per decade of concentration.
        alpha2: f64,
        /// β, 1/K.
        beta: f64,
        /// Reference temperature T0, K.
        t0: f64,
    },
}

impl ZetaModel {
    /// The potential (V) at 1:1 salt `concentration` (mol/m³) and `temperature` (K).
    pub fn evaluate(&self, concentration: f64, temperature: f64) -> Result<f64> {
        match *self {
            Self::Fixed(z) => Check::new("zeta", "V", z).finite(),
            Self::LogLinear {
                alpha1,
                alpha2,
                beta,
                t0,
            } => {
                let c = Check::new("salt", "mol/m^3", concentration).positive()?;
                let t = Check::new("temperature", "K", temperature).positive()?;
                let g = alpha1 + alpha2 * (c / 1000.0).log10();
                Ok(1e-3 * g * (1.0 + beta * (t - t0)))
            }
        }
    }

    /// Checks the model's parameters are finite.
    pub fn validated(self) -> Result<Self> {
        match self {
            Self::Fixed(z) => {
                Check::new("zeta", "V", z).finite()?;
            }
            Self::LogLinear {
                alpha1,
                alpha2,
                beta,
                t0,
            } => {
                Check::new("zeta.alpha1", "mV", alpha1).finite()?;
                Check::new("zeta.alpha2", "mV", alpha2).finite()?;
                Check::new("zeta.beta", "1/K", beta).finite()?;
                Check::new("zeta.t0", "K", t0).positive()?;
            }
        }
        Ok(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::kelvin;
    use approx::assert_relative_eq;

    #[test]
    fn log_linear_hand_values() {
        // APS: α1 = 5.8, α2 = 44.96, β = 0.39e-2/K, T0 = 25 °C, at 50 mM and 25 °C:
        // 5.8 + 44.96 log10(0.05) = 5.8 − 44.96 · 1.30103 = 5.8 − 58.4943 = −52.6943 mV
        let aps = ZetaModel::LogLinear {
            alpha1: 5.8,
            alpha2: 44.96,
            beta: 0.39e-2,
            t0: kelvin(25.0),
        };
        assert_relative_eq!(
            aps.evaluate(50.0, kelvin(25.0)).unwrap(),
            -52.6943e-3,
            max_relative = 1e-5
        );
        // at 80 °C: × (1 + 0.0039·55) = × 1.2145
        assert_relative_eq!(
            aps.evaluate(50.0, kelvin(80.0)).unwrap(),
            -52.6943e-3 * 1.2145,
            max_relative = 1e-5
        );
    }

    #[test]
    fn fixed_ignores_conditions() {
        assert_eq!(
            ZetaModel::Fixed(-0.037).evaluate(1.0, 300.0).unwrap(),
            -0.037
        );
        assert!(ZetaModel::Fixed(f64::NAN).validated().is_err());
    }
}
