//! The parts of a scenario a virtual cell is built from — `[truth]`,
//! `[simulation]`, `[measurement]` — validated into SI units. Every number
//! is checked finite and in range here, one error per problem naming the
//! file and the key.

use crate::error::Result;
use crate::measure::setup::{MeasurementSpec, StationSpec, TrackerSpec};
use crate::model::polygon::Polygon;
use crate::model::transform::Frame;
use crate::scenario::check::{bad, finite, finite3, inside, non_negative, positive};
use crate::scenario::schema::{MeasurementToml, SimulationToml, TruthToml};
use crate::truth::sampler::{SimSettings, Tolerances};
use nalgebra::Point3;
use std::collections::BTreeMap;

/// Shortest baseline between two theodolite stations (m): closer stations
/// triangulate nothing.
pub const MIN_BASELINE: f64 = 0.05;

/// Arcseconds to radians.
fn arcsec(v: f64) -> f64 {
    (v / 3600.0).to_radians()
}

/// A per-joint table (`{ joint = value }`) as a vector over the joints.
fn per_joint(
    file: &str,
    key: &str,
    nominal: &Polygon,
    table: &BTreeMap<String, f64>,
) -> Result<Vec<f64>> {
    let mut out = vec![0.0; nominal.joints.len()];
    for (name, v) in table {
        let j = nominal
            .joint_index(name)
            .ok_or_else(|| bad(file, key, format!("unknown joint '{name}'")))?;
        out[j] = non_negative(file, &format!("{key}.{name}"), *v)?;
    }
    Ok(out)
}

/// `[truth]`: the tolerances of the true robots.
pub fn tolerances(file: &str, nominal: &Polygon, t: &TruthToml) -> Result<Tolerances> {
    let d = Tolerances::default();
    let opt = |key: &str, v: Option<f64>, default: f64, to_si: fn(f64) -> f64| match v {
        Some(v) => non_negative(file, key, v).map(to_si),
        None => Ok(default),
    };
    let wrong_ratio = match &t.wrong_ratio {
        Some(w) => {
            let j = nominal.joint_index(&w.joint).ok_or_else(|| {
                bad(
                    file,
                    "truth.wrong_ratio.joint",
                    format!("unknown joint '{}'", w.joint),
                )
            })?;
            // The true coefficient is nominal × (1 + relative): it must stay
            // of the same sign and not vanish.
            let r = inside(file, "truth.wrong_ratio.relative", w.relative, -1.0, 1.0)?;
            Some((j, r))
        }
        None => None,
    };
    let static_ratio = match t.static_ratio {
        Some(v) if !(v.is_finite() && v >= 1.0) => {
            return Err(bad(
                file,
                "truth.static_ratio",
                format!("static over kinetic friction must be a finite number ≥ 1, got {v}"),
            ));
        }
        Some(v) => v,
        None => d.static_ratio,
    };
    Ok(Tolerances {
        length: opt("truth.length_mm", t.length_mm, d.length, |v| v * 1e-3)?,
        angle: opt("truth.angle_deg", t.angle_deg, d.angle, f64::to_radians)?,
        offset: opt("truth.offset_deg", t.offset_deg, d.offset, f64::to_radians)?,
        ratio: opt("truth.ratio", t.ratio, d.ratio, |v| v)?,
        wrong_ratio,
        eccentricity: opt(
            "truth.eccentricity_deg",
            t.eccentricity_deg,
            d.eccentricity,
            f64::to_radians,
        )?,
        harmonics: opt(
            "truth.harmonics_deg",
            t.harmonics_deg,
            d.harmonics,
            f64::to_radians,
        )?,
        stiffness: opt("truth.stiffness", t.stiffness, d.stiffness, |v| v)?,
        joint_stiffness: {
            let k = per_joint(file, "truth.joint_stiffness", nominal, &t.joint_stiffness)?;
            if let Some((name, _)) = t.joint_stiffness.iter().find(|(_, v)| **v <= 0.0) {
                return Err(bad(
                    file,
                    &format!("truth.joint_stiffness.{name}"),
                    "must be a positive stiffness (N·m/rad, N/m)",
                ));
            }
            k
        },
        backlash: opt(
            "truth.backlash_arcmin",
            t.backlash_arcmin,
            d.backlash,
            |v| (v / 60.0).to_radians(),
        )?,
        friction: per_joint(file, "truth.friction", nominal, &t.friction)?,
        static_ratio,
        mass: opt("truth.mass", t.mass, d.mass, |v| v)?,
        cog: opt("truth.cog_mm", t.cog_mm, d.cog, |v| v * 1e-3)?,
        link_ei: per_joint(file, "truth.link_ei", nominal, &t.link_ei)?,
    })
}

/// Most steps one settle may take.
pub const MAX_STEPS: usize = 100_000_000;

/// `[simulation]`: the settings and the move time and encoder quantum; a
/// key left out takes the validated default for a truth with or without
/// stick-slip (`friction`, [`SimSettings::for_truth`]).
pub fn simulation(
    file: &str,
    s: &SimulationToml,
    friction: bool,
) -> Result<(SimSettings, f64, f64)> {
    let ds = SimSettings::for_truth(friction);
    let dt = s.dt.unwrap_or(ds.dt);
    if !(dt.is_finite() && dt > 0.0 && dt <= 0.01) {
        return Err(bad(
            file,
            "simulation.dt",
            format!("must be in (0, 0.01] s, got {dt}"),
        ));
    }
    // 0 would never be reached: every pose would run to max_steps.
    let settle_speed = positive(
        file,
        "simulation.settle_speed",
        s.settle_speed.unwrap_or(ds.settle_speed),
    )?;
    let max_steps = s.max_steps.unwrap_or(ds.max_steps);
    if max_steps == 0 || max_steps > MAX_STEPS {
        return Err(bad(
            file,
            "simulation.max_steps",
            format!("must be 1 to {MAX_STEPS} steps, got {max_steps}"),
        ));
    }
    let static_below = match s.static_below {
        Some(v) => non_negative(file, "simulation.static_below", v)?,
        None => ds.static_below,
    };
    let move_time = non_negative(
        file,
        "simulation.move_time",
        s.move_time
            .unwrap_or(crate::truth::sampler::DEFAULT_MOVE_TIME),
    )?;
    let encoder = non_negative(
        file,
        "simulation.encoder_resolution",
        s.encoder_resolution.unwrap_or(0.0),
    )?;
    let settings = SimSettings {
        dt,
        settle_speed,
        max_steps,
        static_below,
    };
    Ok((settings, move_time, encoder))
}

/// `[measurement]`: the instrument, the base and the link radius.
pub fn measurement(file: &str, m: &MeasurementToml) -> Result<MeasurementSpec> {
    let sigma = match (m.sigma_arcsec, &m.mocap) {
        (Some(v), _) => non_negative(file, "measurement.sigma_arcsec", v)?,
        (None, Some(_)) => 0.0,
        (None, None) => {
            return Err(bad(
                file,
                "measurement.sigma_arcsec",
                "missing: the angle noise of the theodolites or the tracker",
            ));
        }
    };
    let setup_mm = non_negative(file, "measurement.setup_error_mm", m.setup_error_mm)?;
    let setup_arcsec = non_negative(file, "measurement.setup_error_arcsec", m.setup_error_arcsec)?;
    let link_radius = match m.link_radius {
        Some(r) => positive(file, "measurement.link_radius", r)?,
        None => 0.1,
    };
    let base = match &m.base {
        Some(b) => {
            let xyz = finite3(file, "measurement.base.xyz", b.xyz)?;
            let rpy = finite3(file, "measurement.base.rpy_deg", b.rpy_deg)?;
            Frame::from_xyz_rpy(xyz, rpy.map(f64::to_radians))
        }
        None => Frame::default(),
    };
    let mut stations = Vec::new();
    for (i, s) in m.stations.iter().enumerate() {
        let key = format!("measurement.stations[{i}]");
        let position = Point3::from(finite3(file, &format!("{key}.position"), s.position)?);
        let yaw = finite(file, &format!("{key}.yaw_deg"), s.yaw_deg)?.to_radians();
        if let Some(k) = stations
            .iter()
            .position(|o: &StationSpec| (o.position - position).norm() < MIN_BASELINE)
        {
            return Err(bad(
                file,
                &format!("{key}.position"),
                format!(
                    "{:.3} m from measurement.stations[{k}]: two stations need a baseline of at least {MIN_BASELINE} m to triangulate",
                    (stations[k].position - position).norm()
                ),
            ));
        }
        stations.push(StationSpec { position, yaw });
    }
    let tracker = match &m.tracker {
        Some(t) => Some(TrackerSpec {
            position: Point3::from(finite3(file, "measurement.tracker.position", t.position)?),
            yaw: finite(file, "measurement.tracker.yaw_deg", t.yaw_deg)?.to_radians(),
            sigma_distance: non_negative(
                file,
                "measurement.tracker.sigma_distance_mm",
                t.sigma_distance_mm,
            )? * 1e-3,
        }),
        None => None,
    };
    let mocap = match &m.mocap {
        Some(c) => {
            if tracker.is_some() || !stations.is_empty() {
                return Err(bad(
                    file,
                    "measurement.mocap",
                    "give one instrument: motion capture, a tracker or stations, not several",
                ));
            }
            Some(positive(file, "measurement.mocap.sigma_mm", c.sigma_mm)? * 1e-3)
        }
        None => None,
    };
    match (&tracker, stations.len()) {
        _ if mocap.is_some() => {}
        (Some(_), 0) => {}
        (Some(_), _) => {
            return Err(bad(
                file,
                "measurement.tracker",
                "give either a tracker or stations (measurement.stations), not both",
            ));
        }
        (None, s) if s < 2 => {
            return Err(bad(
                file,
                "measurement.stations",
                format!("{s} station(s): at least two theodolite stations are needed"),
            ));
        }
        _ => {}
    }
    Ok(MeasurementSpec {
        sigma_angle: arcsec(sigma),
        setup_error: setup_mm * 1e-3,
        setup_error_angle: arcsec(setup_arcsec),
        link_radius,
        base,
        stations,
        tracker,
        mocap,
    })
}
