//! Backwash efficiency (SPEC §8): η(t) = 1 − N_attached(t) / N_attached(0), the share of
//! the initially attached particles that the backwash has removed.

use crate::error::{Check, Error, Result};

/// η for each entry of a series of attached counts; the first entry is t = 0.
pub fn backwash_efficiency(n_attached: &[f64]) -> Result<Vec<f64>> {
    let Some(&first) = n_attached.first() else {
        return Err(Error::Invalid {
            parameter: "n_attached".into(),
            reason: "an empty series has no initial count".into(),
        });
    };
    Check::new("n_attached[0]", "1", first).positive()?;
    n_attached
        .iter()
        .enumerate()
        .map(|(k, &n)| {
            Ok(1.0 - Check::new(&format!("n_attached[{k}]"), "1", n).non_negative()? / first)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn efficiency_of_a_series() {
        let e = backwash_efficiency(&[8.0, 6.0, 2.0, 0.0]).unwrap();
        assert_eq!(e, vec![0.0, 0.25, 0.75, 1.0]);
        assert!(backwash_efficiency(&[]).is_err());
        let e = backwash_efficiency(&[0.0, 0.0]).unwrap_err();
        assert!(e.to_string().contains("n_attached[0]") && e.to_string().contains("> 0"));
    }
}
