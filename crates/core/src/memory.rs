//! Memory a user-sized request will take, checked before it is allocated (issue 22): a
//! request for more than the machine has available is refused with the estimate and
//! what is available, instead of the allocator aborting the process.

use crate::error::{Error, Result};

/// Memory available to new allocations, bytes: `MemAvailable` of `/proc/meminfo`
/// (Linux); None where it cannot be read.
pub fn available() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024.0)
}

/// Refuses a request named `parameter` for `count` items of about `bytes_each` bytes
/// when it exceeds the available memory (or 2^50 bytes where that is unknown).
pub fn check(parameter: &str, count: f64, bytes_each: f64) -> Result<()> {
    let need = count * bytes_each;
    let have = available().unwrap_or(2f64.powi(50));
    if need.is_finite() && need <= have {
        return Ok(());
    }
    Err(Error::Invalid {
        parameter: parameter.into(),
        reason: format!(
            "{count:e} needs about {:.3} GB of memory, and {:.3} GB are available",
            need / 1e9,
            have / 1e9
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A request of 1e12 items of 100 bytes (100 TB) is refused naming the parameter; a
    /// kilobyte passes.
    #[test]
    fn refuses_more_than_the_machine_has() {
        let e = check("points", 1e12, 100.0).unwrap_err().to_string();
        assert!(e.contains("points") && e.contains("GB"), "{e}");
        assert!(check("points", 10.0, 100.0).is_ok());
    }
}
