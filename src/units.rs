//! Units of a measurement file (`--length-unit`, `--angle-unit`): factors
//! to SI for reading, and names for quoting a value back to the user in the
//! units of the file it came from.

use crate::error::{Error, Result};

/// Units of a measurement file: factors to metres and radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Units {
    /// Metres per length unit (1 for m, 1e-3 for mm).
    pub length: f64,
    /// Radians per angle unit (1 for rad, π/180 for deg).
    pub angle: f64,
}

impl Default for Units {
    fn default() -> Self {
        Units {
            length: 1.0,
            angle: 1.0,
        }
    }
}

impl Units {
    /// Parses `m`/`mm` and `rad`/`deg`.
    pub fn parse(length: &str, angle: &str) -> Result<Units> {
        let length = match length {
            "m" => 1.0,
            "mm" => 1e-3,
            o => {
                return Err(Error::Option(format!("--length-unit '{o}': use m or mm")));
            }
        };
        let angle = match angle {
            "rad" => 1.0,
            "deg" => std::f64::consts::PI / 180.0,
            o => {
                return Err(Error::Option(format!("--angle-unit '{o}': use rad or deg")));
            }
        };
        Ok(Units { length, angle })
    }

    /// The length unit's name (`m`, `mm`).
    pub fn length_name(&self) -> &'static str {
        if self.length == 1.0 { "m" } else { "mm" }
    }

    /// The angle unit's name (`rad`, `deg`).
    pub fn angle_name(&self) -> &'static str {
        if self.angle == 1.0 { "rad" } else { "deg" }
    }

    /// A joint value `v` (SI: rad, or m when `prismatic`) in the file's
    /// unit, with the unit's name.
    pub fn joint(&self, prismatic: bool, v: f64) -> (f64, &'static str) {
        if prismatic {
            (v / self.length, self.length_name())
        } else {
            (v / self.angle, self.angle_name())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_go_back_to_the_file_units() {
        let u = Units::parse("mm", "deg").unwrap();
        let (v, name) = u.joint(false, -1.8433);
        assert_eq!(name, "deg");
        assert!((v - (-105.6137)).abs() < 1e-3, "{v}");
        assert_eq!(u.joint(true, 0.25), (250.0, "mm"));
        let si = Units::default();
        assert_eq!(si.joint(false, 1.5), (1.5, "rad"));
        assert_eq!((si.length_name(), si.angle_name()), ("m", "rad"));
        assert!(Units::parse("in", "rad").is_err());
    }
}
