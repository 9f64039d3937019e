//! Checks of scenario values: one error per problem, naming the file and the
//! key, before any work starts.

use crate::error::{Error, Result};

/// The error for key `key` of `file`.
pub fn bad(file: &str, key: &str, what: impl std::fmt::Display) -> Error {
    Error::description(file, format!("key '{key}': {what}"))
}

/// A finite number ≥ 0.
pub fn non_negative(file: &str, key: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(bad(
            file,
            key,
            format!("must be a finite number ≥ 0, got {v}"),
        ))
    }
}

/// A finite number > 0.
pub fn positive(file: &str, key: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(bad(
            file,
            key,
            format!("must be a finite number > 0, got {v}"),
        ))
    }
}

/// A finite number.
pub fn finite(file: &str, key: &str, v: f64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(bad(file, key, format!("must be a finite number, got {v}")))
    }
}

/// Every component finite.
pub fn finite3(file: &str, key: &str, v: [f64; 3]) -> Result<[f64; 3]> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(v)
    } else {
        Err(bad(
            file,
            key,
            format!("every component must be a finite number, got {v:?}"),
        ))
    }
}

/// A number in the open interval `(lo, hi)`.
pub fn inside(file: &str, key: &str, v: f64, lo: f64, hi: f64) -> Result<f64> {
    if v.is_finite() && v > lo && v < hi {
        Ok(v)
    } else {
        Err(bad(file, key, format!("must be in ({lo}, {hi}), got {v}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_file_and_key() {
        let e = non_negative("s.toml", "truth.mass", -1.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "s.toml: key 'truth.mass': must be a finite number ≥ 0, got -1"
        );
        assert!(positive("s", "k", 0.0).is_err());
        assert!(finite("s", "k", f64::INFINITY).is_err());
        assert!(finite3("s", "k", [0.0, f64::NAN, 0.0]).is_err());
        assert!(inside("s", "k", -1.0, -1.0, 1.0).is_err());
        assert_eq!(inside("s", "k", 0.5, -1.0, 1.0).unwrap(), 0.5);
    }
}
