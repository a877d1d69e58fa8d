//! Typed errors of the core. Every message names the parameter, its unit and the
//! valid range, so that the Python layer can raise a `ValueError` with it verbatim.

use thiserror::Error;

/// Result alias of the core.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// An error of the core.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum Error {
    /// A parameter outside its valid range (or not finite).
    #[error("{parameter} = {value:e} {unit} is out of range: valid is {valid}")]
    OutOfRange {
        /// Parameter name as the user sees it.
        parameter: String,
        /// SI unit of the parameter ("1" for dimensionless).
        unit: &'static str,
        /// The rejected value.
        value: f64,
        /// The valid range, in words (e.g. "> 0 m", "0 to 100 °C").
        valid: String,
    },
    /// A material name that is not in the library.
    #[error("unknown material {name:?}: known materials are {known}")]
    UnknownMaterial {
        /// The name asked for.
        name: String,
        /// Comma-separated list of the library's names.
        known: String,
    },
    /// A request that is inconsistent (e.g. a geometry without a second particle).
    #[error("invalid {parameter}: {reason}")]
    Invalid {
        /// What was invalid.
        parameter: String,
        /// Why.
        reason: String,
    },
    /// An I/O or HDF5 failure.
    #[error("I/O error on {path}: {reason}")]
    Io {
        /// The file concerned.
        path: String,
        /// The underlying error.
        reason: String,
    },
}

/// Checks a parameter against a range; the building block of every validation.
#[derive(Debug, Clone, Copy)]
pub struct Check<'a> {
    name: &'a str,
    unit: &'static str,
    value: f64,
}

impl<'a> Check<'a> {
    /// Starts checking `value` of parameter `name` in `unit`; not-finite values fail every check.
    pub fn new(name: &'a str, unit: &'static str, value: f64) -> Self {
        Self { name, unit, value }
    }

    fn fail(&self, valid: String) -> Error {
        Error::OutOfRange {
            parameter: self.name.to_string(),
            unit: self.unit,
            value: self.value,
            valid,
        }
    }

    /// Requires a finite value.
    pub fn finite(self) -> Result<f64> {
        if self.value.is_finite() {
            Ok(self.value)
        } else {
            Err(self.fail("a finite number".into()))
        }
    }

    /// Requires a finite value > 0.
    pub fn positive(self) -> Result<f64> {
        if self.value.is_finite() && self.value > 0.0 {
            Ok(self.value)
        } else {
            Err(self.fail(format!("> 0 {}", self.unit)))
        }
    }

    /// Requires a finite value ≥ 0.
    pub fn non_negative(self) -> Result<f64> {
        if self.value.is_finite() && self.value >= 0.0 {
            Ok(self.value)
        } else {
            Err(self.fail(format!(">= 0 {}", self.unit)))
        }
    }

    /// Requires lo ≤ value ≤ hi.
    pub fn within(self, lo: f64, hi: f64) -> Result<f64> {
        if self.value.is_finite() && self.value >= lo && self.value <= hi {
            Ok(self.value)
        } else {
            Err(self.fail(format!("{lo} to {hi} {}", self.unit)))
        }
    }

    /// Requires lo < value < hi (open interval).
    pub fn between_open(self, lo: f64, hi: f64) -> Result<f64> {
        if self.value.is_finite() && self.value > lo && self.value < hi {
            Ok(self.value)
        } else {
            Err(self.fail(format!("strictly between {lo} and {hi} {}", self.unit)))
        }
    }

    /// Requires lo < value ≤ hi.
    pub fn open_closed(self, lo: f64, hi: f64) -> Result<f64> {
        if self.value.is_finite() && self.value > lo && self.value <= hi {
            Ok(self.value)
        } else {
            Err(self.fail(format!("> {lo} and <= {hi} {}", self.unit)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn message_names_parameter_unit_and_range() {
        let e = Check::new("radius", "m", -1e-6).positive().unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("radius"), "{msg}");
        assert!(msg.contains("> 0 m"), "{msg}");
        assert!(msg.contains("-1e-6"), "{msg}");
    }

    #[test]
    fn nan_fails_every_check() {
        for r in [
            Check::new("x", "m", f64::NAN).finite(),
            Check::new("x", "m", f64::NAN).positive(),
            Check::new("x", "m", f64::NAN).non_negative(),
            Check::new("x", "m", f64::NAN).within(0.0, 1.0),
            Check::new("x", "m", f64::NAN).between_open(0.0, 1.0),
            Check::new("x", "m", f64::NAN).open_closed(0.0, 1.0),
        ] {
            assert!(r.is_err());
        }
    }

    #[test]
    fn bounds_are_inclusive_or_open_as_named() {
        assert!(Check::new("e", "1", 1.0).open_closed(0.0, 1.0).is_ok());
        assert!(Check::new("e", "1", 0.0).open_closed(0.0, 1.0).is_err());
        assert!(Check::new("nu", "1", 0.5).between_open(-1.0, 0.5).is_err());
        assert!(Check::new("t", "°C", 100.0).within(0.0, 100.0).is_ok());
        assert!(Check::new("c", "mol/m^3", 0.0).positive().is_err());
        assert!(Check::new("c", "mol/m^3", 0.0).non_negative().is_ok());
    }
}
