//! The calibration model: what the identification fits (docs/DESIGN.md §2).

pub mod approach;
pub mod build;
pub mod chain;
pub mod compensate;
pub mod configuration;
pub mod gear;
pub mod inverse;
pub mod params;
pub mod polygon;
pub mod predict;
pub mod robot_toml;
pub mod statics;
pub mod transform;
pub mod urdf;

pub use build::KinematicModel;
