//! `bench verify` as a library call: a calibrated robot checked on new
//! measurements (base frame and points re-registered, nothing else
//! fitted), with the drift test of every joint's zero offset; the nominal
//! robot, if given, measured the same way for comparison.

use crate::api::{Limits, Measurements, Naming, Robot, load_measurements};
use crate::error::{Error, Result};
use crate::identify::solve::gauss_newton::GnOptions;
use crate::io::measurements::Units;
use crate::io::output_set::{check_writable, commit};
use crate::model::KinematicModel;
use crate::report::verification::{VERIFY_OUTPUTS, render_verification};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

pub use crate::identify::verify::Verification;

/// Verifies `calibrated` on every row of `data` (named `source` in
/// messages), the data's points being the robot's measured points; the
/// `nominal` robot (same joints; its single point stands for the
/// calibrated robot's points) is re-registered on the same data for
/// comparison. Nothing is written ([`write_verification`]).
pub fn verify(
    calibrated: &Robot,
    nominal: Option<&Robot>,
    data: &Measurements,
    source: &str,
    limits: Limits,
) -> Result<Verification> {
    let model = if calibrated.p == calibrated.model.params.nominal() {
        calibrated.model.clone()
    } else {
        KinematicModel::new(calibrated.polygon(), &calibrated.source)?
    };
    let poly = &model.polygon;
    if data.points != poly.tools.len() {
        return Err(Error::Input(format!(
            "{source}: {} measured points per pose, {} describes {} (choose them with --points)",
            data.points,
            calibrated.source,
            poly.tools.len()
        )));
    }
    let obs: Vec<_> = data.rows.iter().map(|r| r.1.clone()).collect();
    if limits == Limits::Check {
        Measurements {
            file: source.to_string(),
            ..data.clone()
        }
        .check_limits(poly)?;
    }
    // Data in another unit than read (as `calibrate` refuses them): the
    // points' spread against the calibrated robot's at the same joints.
    crate::identify::checks::plausibility::check_scale_in(&model, &obs, &data.units)
        .map_err(|e| Error::within(format!("verifying {} on {source}", calibrated.source), e))?;
    let nominal = match nominal {
        Some(n) => {
            let names = |p: &crate::model::polygon::Polygon| -> Vec<String> {
                p.joints.iter().map(|j| j.name.clone()).collect()
            };
            let mut np = n.polygon();
            if names(&np) != names(poly) {
                return Err(Error::Input(format!(
                    "{}: joints {:?}, the calibrated robot has {:?}",
                    n.source,
                    names(&np),
                    names(poly)
                )));
            }
            if np.tools.len() == 1 && data.points > 1 {
                np.tools = poly.tools.clone();
            }
            Some(KinematicModel::new(np, &n.source)?)
        }
        None => None,
    };
    crate::identify::verify::verify(
        &model,
        nominal.as_ref(),
        &obs,
        source,
        &GnOptions::default(),
    )
    .map(|mut v| {
        // The file's point numbers (after --points), as its columns say.
        let number = |k: usize| data.point_numbers.get(k - 1).copied().unwrap_or(k);
        for r in &mut v.residuals {
            r.1 = number(r.1);
        }
        for o in &mut v.report.outliers {
            o.point = number(o.point);
        }
        v
    })
    .map_err(|e| Error::within(format!("verifying {}", calibrated.source), e))
}

/// Writes a verification's files (`report.json`, `report.md`,
/// `residuals.csv`) into `dir`, all or nothing.
pub fn write_verification(v: &Verification, dir: &Path) -> Result<()> {
    check_writable(dir, true)?;
    let files = render_verification(v)?;
    commit(dir, &files, &VERIFY_OUTPUTS)
}

/// The settings of a verification as a user gives them (`bench verify`'s
/// flags), with their defaults.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct VerifySettings {
    /// Length unit of the data file: `m` or `mm`.
    pub length_unit: String,
    /// Angle unit of the data file: `rad` or `deg`.
    pub angle_unit: String,
    /// Measured points to use, 1-based, comma-separated; `None`: all.
    pub points: Option<String>,
    /// Accept joint values outside the description's limits.
    pub allow_outside_limits: bool,
    /// How the settings are named in messages.
    pub naming: Naming,
}

impl Default for VerifySettings {
    fn default() -> Self {
        let c = crate::api::CalibrateSettings::default();
        VerifySettings {
            length_unit: c.length_unit,
            angle_unit: c.angle_unit,
            points: None,
            allow_outside_limits: false,
            naming: Naming::Flags,
        }
    }
}

/// The input files of `bench verify`.
#[derive(Debug, Clone, Copy)]
pub struct VerificationFiles<'a> {
    /// A `bench calibrate` output directory (its `calibrated.toml`) or a
    /// `calibrated.toml` itself.
    pub calibrated: &'a Path,
    /// The new measurements (every row is used).
    pub data: &'a Path,
    /// The nominal description, to compare with.
    pub nominal: Option<&'a Path>,
    /// URDF root link of the nominal's chain.
    pub root: Option<&'a str>,
    /// URDF tip link of the nominal's chain.
    pub tip: Option<&'a str>,
}

/// A calibrated robot from a `bench calibrate` output directory (its
/// `calibrated.toml`) or from a `calibrated.toml`, with the directory it is
/// in. The calibration's `report.json` beside it, if any, must have
/// calibrated as many joints: a `calibrated.toml` edited to other joints is
/// not that calibration.
pub fn load_calibrated(path: &Path) -> Result<(Robot, PathBuf)> {
    let file = if path.is_dir() {
        path.join("calibrated.toml")
    } else {
        path.to_path_buf()
    };
    let dir = file.parent().unwrap_or(Path::new(".")).to_path_buf();
    let robot = Robot::load(&file, None, None)?;
    if let Ok(text) = std::fs::read_to_string(dir.join("report.json"))
        && let Ok(rep) = serde_json::from_str::<serde_json::Value>(&text)
    {
        let joints = rep["joint_ranges"].as_array().map(Vec::len).or_else(|| {
            rep["parameters"].as_array().and_then(|ps| {
                ps.iter()
                    .filter_map(|p| {
                        p["name"]
                            .as_str()?
                            .split_once('.')?
                            .0
                            .strip_prefix('j')?
                            .parse::<usize>()
                            .ok()
                    })
                    .max()
            })
        });
        if let Some(n) = joints
            && n != robot.dof()
        {
            return Err(Error::description(
                file.display().to_string(),
                format!(
                    "{} joints, but the calibration's report.json beside it calibrated {n}: the description was changed after the calibration",
                    robot.dof()
                ),
            ));
        }
    }
    Ok((robot, dir))
}

/// `bench verify` on files: the calibrated robot ([`load_calibrated`]) and
/// the nominal one loaded, the data read in `settings`' units with their
/// chosen points, verified ([`verify`]) and written into `out`, all or
/// nothing — never into the calibration's own directory (its report.json,
/// report.md and residuals.csv would be replaced and the rest kept).
pub fn verify_files(
    files: &VerificationFiles<'_>,
    settings: &VerifySettings,
    out: &Path,
) -> Result<Verification> {
    let units = Units::parse(&settings.length_unit, &settings.angle_unit)?;
    check_writable(out, true)?;
    let dir = if files.calibrated.is_dir() {
        files.calibrated.to_path_buf()
    } else {
        files
            .calibrated
            .parent()
            .unwrap_or(Path::new("."))
            .to_path_buf()
    };
    if let (Ok(o), Ok(c)) = (out.canonicalize(), dir.canonicalize())
        && o == c
    {
        return Err(Error::Option(format!(
            "{} {}: that is the calibration's directory (its report.json, report.md and residuals.csv would be replaced); give another",
            settings.naming.name("out"),
            out.display()
        )));
    }
    let (robot, _) = load_calibrated(files.calibrated)?;
    let mut data = load_measurements(files.data, &robot, units)?;
    if let Some(spec) = &settings.points {
        data.select_points(spec, &settings.naming.name("points"))?;
    }
    let nominal = files
        .nominal
        .map(|n| Robot::load(n, files.root, files.tip))
        .transpose()?;
    let limits = if settings.allow_outside_limits {
        Limits::Allow
    } else {
        Limits::Check
    };
    let v = verify(&robot, nominal.as_ref(), &data, &data.file.clone(), limits)?;
    write_verification(&v, out)?;
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::api::{self, CalibrateSettings, Split};

    /// A calibrated robot verifies the same whether it is the calibration's
    /// own (`Robot::calibrated`, parameters off the nominal) or its
    /// `toml_string` written and loaded again — so that TOML holds the
    /// calibrated geometry, not the nominal one. (On the kinematic
    /// description: with masses, the TOML of a changed geometry moves the
    /// points by µm — 6 µm here with the masses of `six_axis.toml` — a
    /// known limit of the statics' round trip, not of this call.)
    #[test]
    fn a_calibrated_robot_and_its_toml_verify_alike() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let nominal = Robot::load(
            &root.join("scenarios/robots/six_axis_kinematic.toml"),
            None,
            None,
        )
        .unwrap();
        // The measured robot: the nominal one with its parameters moved by
        // up to 0.1 mm / 0.1 mrad; 80 poses, the last 30 for verification.
        let mut truth = nominal.clone();
        for (i, v) in truth.p.iter_mut().enumerate() {
            *v += 1e-4 * ((i as f64) * 0.7).sin();
        }
        let n = nominal.dof();
        let q: Vec<f64> = (0..80 * n)
            .map(|k| 1.2 * ((k as f64) * 1.37).sin())
            .collect();
        let points = truth.forward(&q, None).unwrap();
        let split: Vec<Split> = (0..80)
            .map(|i| if i < 50 { Split::Ident } else { Split::Verif })
            .collect();
        let count = points.len() / 3 / 80;
        let data =
            api::measurements_from_arrays(&nominal, &q, &points, count, Some(&split)).unwrap();
        let settings = CalibrateSettings {
            groups: Some("kinematic".into()),
            approach: "off".into(),
            sigma_mm: Some(1e-3),
            allow_outside_limits: true,
            ..CalibrateSettings::default()
        };
        let cal = api::calibrate(&nominal, &data, None, &settings).unwrap();
        let calibrated = Robot::calibrated(&cal, &nominal);
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("calibrated.toml");
        std::fs::write(&file, calibrated.toml_string()).unwrap();
        let reloaded = Robot::load(&file, None, None).unwrap();
        let (a, b) = (
            calibrated.forward(&q, None).unwrap(),
            reloaded.forward(&q, None).unwrap(),
        );
        let before = nominal.forward(&q, None).unwrap();
        let gap = |u: &[f64], w: &[f64]| {
            u.iter()
                .zip(w)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
        };
        assert!(gap(&a, &b) < 1e-9, "TOML round trip: {:e} m", gap(&a, &b));
        assert!(gap(&a, &before) > 1e-5, "the calibration moved nothing");
        let mut verif = data.clone();
        verif.rows.retain(|r| r.0 == Split::Verif);
        let v1 = verify(&calibrated, None, &verif, "verif", Limits::Allow).unwrap();
        let v2 = verify(&reloaded, Some(&nominal), &verif, "verif", Limits::Allow).unwrap();
        let (r1, r2) = (v1.report.calibrated.rms_mm, v2.report.calibrated.rms_mm);
        assert!((r1 - r2).abs() < 1e-6, "{r1} vs {r2}");
        let nom = v2.report.nominal.as_ref().unwrap().rms_mm;
        // Measured: 0.050 mm calibrated, 0.245 mm nominal (the significance
        // rule keeps only the parameters the data support at σ = 1 µm).
        assert!(r2 < 0.5 * nom, "calibrated {r2} mm, nominal {nom} mm");
    }
}
