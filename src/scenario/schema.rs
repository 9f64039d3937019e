//! The TOML schema of a scenario file: one schema for `bench run`,
//! `bench study` and `bench simulate`. Unknown keys are errors. Every key is
//! listed once, with its unit and default, in docs/reference/scenario-keys.md's
//! table; a test checks that table against these structs.

use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// A wrong transmission coefficient.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WrongRatio {
    /// Joint name.
    pub joint: String,
    /// Relative error of its coefficient, in (−1, 1).
    pub relative: f64,
}

/// `[truth]`: the tolerances one true robot is drawn from.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct TruthToml {
    pub(crate) robot: Option<PathBuf>,
    pub(crate) length_mm: Option<f64>,
    pub(crate) angle_deg: Option<f64>,
    pub(crate) offset_deg: Option<f64>,
    pub(crate) ratio: Option<f64>,
    pub(crate) wrong_ratio: Option<WrongRatio>,
    pub(crate) eccentricity_deg: Option<f64>,
    pub(crate) harmonics_deg: Option<f64>,
    pub(crate) stiffness: Option<f64>,
    #[serde(default)]
    pub(crate) joint_stiffness: BTreeMap<String, f64>,
    pub(crate) backlash_arcmin: Option<f64>,
    #[serde(default)]
    pub(crate) friction: BTreeMap<String, f64>,
    pub(crate) static_ratio: Option<f64>,
    pub(crate) mass: Option<f64>,
    pub(crate) cog_mm: Option<f64>,
    #[serde(default)]
    pub(crate) link_ei: BTreeMap<String, f64>,
}

/// `[simulation]`: time stepping and the settle.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SimulationToml {
    pub(crate) dt: Option<f64>,
    pub(crate) settle_speed: Option<f64>,
    pub(crate) max_steps: Option<usize>,
    pub(crate) static_below: Option<f64>,
    pub(crate) move_time: Option<f64>,
    pub(crate) encoder_resolution: Option<f64>,
}

/// A theodolite station.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StationToml {
    pub(crate) position: [f64; 3],
    #[serde(default)]
    pub(crate) yaw_deg: f64,
}

/// The robot base in the measuring frame.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseDegToml {
    pub(crate) xyz: [f64; 3],
    #[serde(default)]
    pub(crate) rpy_deg: [f64; 3],
}

/// A laser tracker.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackerToml {
    pub(crate) position: [f64; 3],
    #[serde(default)]
    pub(crate) yaw_deg: f64,
    pub(crate) sigma_distance_mm: f64,
}

/// A motion-capture system.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MocapToml {
    pub(crate) sigma_mm: f64,
}

/// `[measurement]`: the measuring system and where the robot stands in it.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasurementToml {
    pub(crate) sigma_arcsec: Option<f64>,
    #[serde(default)]
    pub(crate) setup_error_mm: f64,
    #[serde(default)]
    pub(crate) setup_error_arcsec: f64,
    pub(crate) link_radius: Option<f64>,
    pub(crate) base: Option<BaseDegToml>,
    #[serde(default)]
    pub(crate) stations: Vec<StationToml>,
    pub(crate) tracker: Option<TrackerToml>,
    pub(crate) mocap: Option<MocapToml>,
}

/// `[poses]`: the planned pose sets of a bench run.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PosesToml {
    pub(crate) identification: usize,
    pub(crate) verification: usize,
    pub(crate) selection: Option<String>,
    pub(crate) candidates: Option<usize>,
    pub(crate) floor_z: Option<f64>,
    pub(crate) select_for: Option<String>,
    pub(crate) seed: Option<u64>,
    pub(crate) file: Option<PathBuf>,
}

/// `[identify]`: the table rows of a bench run.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IdentifyToml {
    pub(crate) codes: Vec<String>,
    pub(crate) compensation: Option<String>,
    pub(crate) rank_tolerance: Option<f64>,
    pub(crate) select: Option<String>,
    pub(crate) significance: Option<f64>,
    pub(crate) folds: Option<usize>,
    pub(crate) approach: Option<String>,
}

/// `[monte_carlo]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct MonteCarloToml {
    pub(crate) robots: Option<usize>,
    pub(crate) plans: Option<usize>,
}

/// The whole file. `[poses]` and `[identify]` are needed by `bench run` and
/// `bench study` only; `bench simulate` reads the same file without them.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioToml {
    pub(crate) name: Option<String>,
    pub(crate) robot: PathBuf,
    pub(crate) seed: u64,
    pub(crate) payload_kg: Option<f64>,
    #[serde(default)]
    pub(crate) truth: TruthToml,
    #[serde(default)]
    pub(crate) simulation: SimulationToml,
    pub(crate) measurement: MeasurementToml,
    pub(crate) poses: Option<PosesToml>,
    pub(crate) identify: Option<IdentifyToml>,
    #[serde(default)]
    pub(crate) monte_carlo: MonteCarloToml,
}

#[cfg(test)]
pub(crate) mod keys {
    //! The schema's field names, read from the derived `Deserialize` impls
    //! (which pass every field name to `deserialize_struct`), so the reference
    //! table is checked against the code, not against a second list.

    use serde::de::{self, Deserialize, Visitor};
    use std::fmt;

    #[derive(Debug)]
    struct Fields(Vec<&'static str>);

    impl fmt::Display for Fields {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            write!(f, "fields")
        }
    }
    impl std::error::Error for Fields {}
    impl de::Error for Fields {
        fn custom<T: fmt::Display>(_: T) -> Self {
            Fields(Vec::new())
        }
    }

    struct Probe;

    impl<'de> de::Deserializer<'de> for Probe {
        type Error = Fields;
        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Fields> {
            Err(Fields(Vec::new()))
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            _: V,
        ) -> Result<V::Value, Fields> {
            Err(Fields(fields.to_vec()))
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
            bytes byte_buf option unit unit_struct newtype_struct seq tuple
            tuple_struct map enum identifier ignored_any
        }
    }

    /// The field names of a derived struct.
    pub fn of<'de, T: Deserialize<'de>>() -> Vec<&'static str> {
        match T::deserialize(Probe) {
            Err(Fields(f)) => f,
            Ok(_) => Vec::new(),
        }
    }
}
