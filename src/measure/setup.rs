//! One measuring campaign (docs/DESIGN.md §5): the scenario's instrument with the
//! set-up error of this campaign drawn once, the robot's base in the
//! measuring frame, and the link capsules that block the lines of sight.

use crate::measure::mocap::Mocap;
use crate::measure::theodolite::{Station, TheodoliteSystem};
use crate::measure::tracker::LaserTracker;
use crate::measure::{Capsule, blocked};
use crate::model::transform::Frame;
use crate::seeds;
use nalgebra::{Point3, Rotation3, Vector3};
use rand_distr::{Distribution, Normal};

/// A theodolite station as surveyed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StationSpec {
    /// Position in the measuring frame (m).
    pub position: Point3<f64>,
    /// Direction of the zero of the horizontal circle: a rotation about the
    /// measuring frame's z (rad). It sets no field of view: a station sees
    /// every direction its line of sight is free in.
    pub yaw: f64,
}

/// A laser tracker as surveyed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackerSpec {
    /// Position in the measuring frame (m).
    pub position: Point3<f64>,
    /// Zero of the horizontal angle about z (rad).
    pub yaw: f64,
    /// Distance noise (m, σ).
    pub sigma_distance: f64,
}

/// The measuring system of a scenario, validated, in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasurementSpec {
    /// Angle noise per reading (rad, σ).
    pub sigma_angle: f64,
    /// Station survey error per coordinate (m, σ).
    pub setup_error: f64,
    /// Station orientation error per axis (rad, σ).
    pub setup_error_angle: f64,
    /// Capsule radius of a link whose description gives no `body.radius` (m).
    pub link_radius: f64,
    /// Robot base in the measuring frame.
    pub base: Frame,
    /// Theodolite stations (empty with a tracker).
    pub stations: Vec<StationSpec>,
    /// A laser tracker instead of the stations.
    pub tracker: Option<TrackerSpec>,
    /// A motion-capture system instead of the stations: noise per
    /// coordinate (m, σ).
    pub mocap: Option<f64>,
}

/// Rotation about z by `yaw`.
fn yaw_matrix(yaw: f64) -> nalgebra::Matrix3<f64> {
    *Rotation3::from_euler_angles(0.0, 0.0, yaw).matrix()
}

/// The theodolites of robot `robot`'s campaign: the true station poses
/// differ from the surveyed ones by the set-up error, drawn once from the
/// stream (seed, robot, `measure.setup`).
pub fn theodolites(m: &MeasurementSpec, seed: u64, robot: u64) -> TheodoliteSystem {
    theodolites_set_up(m, seed, robot, 1)
}

/// [`theodolites`] as set up for measuring session `session` (1-based):
/// session 1 draws from stream `measure.setup`, session `k > 1` from
/// `measure.setup.s<k>` (the stations surveyed anew).
pub fn theodolites_set_up(
    m: &MeasurementSpec,
    seed: u64,
    robot: u64,
    session: u32,
) -> TheodoliteSystem {
    let purpose = if session <= 1 {
        "measure.setup".to_string()
    } else {
        format!("measure.setup.s{session}")
    };
    let mut rng = seeds::rng(seed, robot, &purpose);
    let nl = Normal::new(0.0, m.setup_error.max(1e-300)).ok();
    let na = Normal::new(0.0, m.setup_error_angle.max(1e-300)).ok();
    let stations = m
        .stations
        .iter()
        .map(|s| {
            let rot = yaw_matrix(s.yaw);
            let mut dl = || nl.map_or(0.0, |n| n.sample(&mut rng));
            let err_p = Vector3::new(dl(), dl(), dl());
            let mut da = || na.map_or(0.0, |n| n.sample(&mut rng));
            let err_r = Rotation3::from_scaled_axis(Vector3::new(da(), da(), da()));
            Station {
                position: s.position + err_p,
                rotation: err_r.matrix() * rot,
                surveyed_position: s.position,
                surveyed_rotation: rot,
            }
        })
        .collect();
    TheodoliteSystem {
        stations,
        sigma_angle: m.sigma_angle,
    }
}

/// One measuring campaign of one robot.
#[derive(Debug)]
pub struct MeasuringSetup {
    /// The theodolites (no stations with a tracker).
    pub system: TheodoliteSystem,
    /// The laser tracker, if the scenario measures with one.
    pub tracker: Option<LaserTracker>,
    /// The motion-capture system, if the scenario measures with one.
    pub mocap: Option<Mocap>,
    /// Robot base in the measuring frame.
    pub base: Frame,
    /// Capsule radius per link (m).
    pub radii: Vec<f64>,
}

impl MeasuringSetup {
    /// The campaign of robot `robot` of a run with seed `seed`; `radii` are
    /// the links' capsule radii (`body.radius`, else the scenario's).
    pub fn new(m: &MeasurementSpec, seed: u64, robot: u64, radii: Vec<f64>) -> MeasuringSetup {
        MeasuringSetup::for_session(m, seed, robot, radii, 1)
    }

    /// [`MeasuringSetup::new`] for measuring session `session` (1-based; the
    /// instrument set up anew for every session).
    pub fn for_session(
        m: &MeasurementSpec,
        seed: u64,
        robot: u64,
        radii: Vec<f64>,
        session: u32,
    ) -> MeasuringSetup {
        MeasuringSetup {
            system: theodolites_set_up(m, seed, robot, session),
            tracker: m.tracker.as_ref().map(|t| LaserTracker {
                position: t.position,
                rotation: yaw_matrix(t.yaw),
                sigma_distance: t.sigma_distance,
                sigma_angle: m.sigma_angle,
            }),
            mocap: m.mocap.map(|sigma| Mocap { sigma }),
            base: m.base,
            radii,
        }
    }

    /// Measures points `tools` (robot frame) with the links — capsules
    /// between consecutive true joint axis points `links` (robot frame), the
    /// capsule from joint `i`'s point with radius `radii[i]` — blocking the
    /// lines of sight; `None` for a point not measured.
    pub fn measure_points(
        &self,
        links: &[Point3<f64>],
        tools: &[Point3<f64>],
        rng: &mut impl rand::Rng,
    ) -> Vec<Option<Point3<f64>>> {
        let obstacles: Vec<Capsule> = links
            .windows(2)
            .enumerate()
            .map(|(i, w)| Capsule {
                a: self.base.transform_point(&w[0]),
                b: self.base.transform_point(&w[1]),
                radius: self.radii[i],
            })
            .collect();
        tools
            .iter()
            .map(|x| {
                let x = self.base.transform_point(x);
                match (&self.mocap, &self.tracker) {
                    (Some(m), _) => Some(m.measure(&x, rng)),
                    (None, Some(t)) => t.measure(&x, &obstacles, rng),
                    (None, None) => self.system.measure(&x, &obstacles, rng),
                }
            })
            .collect()
    }

    /// Stations (surveyed poses) with a free line of sight to `x`, given in
    /// the robot frame with obstacles in the robot frame: the planner's view.
    pub fn seen_by(&self, x: &Point3<f64>, obstacles: &[Capsule]) -> Vec<usize> {
        // Motion capture: cameras all around (no line of sight modelled).
        if self.mocap.is_some() {
            return vec![0];
        }
        let xw = self.base.transform_point(x);
        let obs: Vec<Capsule> = obstacles
            .iter()
            .map(|c| Capsule {
                a: self.base.transform_point(&c.a),
                b: self.base.transform_point(&c.b),
                radius: c.radius,
            })
            .collect();
        match &self.tracker {
            Some(t) => {
                if blocked(&t.position, &xw, &obs) {
                    vec![]
                } else {
                    vec![0]
                }
            }
            None => self
                .system
                .stations
                .iter()
                .enumerate()
                .filter(|(_, s)| !blocked(&s.surveyed_position, &xw, &obs))
                .map(|(i, _)| i)
                .collect(),
        }
    }

    /// Whether the instrument would measure `x` (robot frame): two stations,
    /// or the tracker.
    pub fn visible(&self, x: &Point3<f64>, obstacles: &[Capsule]) -> bool {
        let need = if self.tracker.is_some() || self.mocap.is_some() {
            1
        } else {
            2
        };
        self.seen_by(x, obstacles).len() >= need
    }
}
