//! The virtual cell: one sampled true robot, its simulated multibody, the
//! controller's encoder and the measuring set-up, behind
//! [`Cell::measure`] and [`Cell::position`]. `bench simulate`, the bench,
//! the study and the spread diagnosis all move and measure robots through it.
//!
//! The truth is read only here, to build the simulator and to report where a
//! point really is; the calibration model never sees it.

pub mod dataset;

use crate::error::Result;
use crate::identify::solve::problem::Observation;
use crate::measure::setup::{MeasurementSpec, MeasuringSetup};
use crate::model::polygon::Polygon;
use crate::seeds;
use crate::truth::sampler::{SimSettings, Tolerances, sample};
use crate::truth::sim::SimRobot;
use nalgebra::Point3;
use rand_chacha::ChaCha8Rng;

/// What a cell is built from: the nominal robot, the distribution of true
/// robots, the simulation settings and the measuring system (a scenario
/// without its poses and table rows).
#[derive(Debug, Clone)]
pub struct CellSpec {
    /// The nominal description (payload mass applied): what the controller
    /// knows.
    pub nominal: Polygon,
    /// The description the true robots are drawn around, where it is not
    /// the nominal one (`truth.robot`: e.g. a real robot as its calibration
    /// found it); the same joints and points.
    pub truth_nominal: Option<Polygon>,
    /// The run's seed.
    pub seed: u64,
    /// The measuring system.
    pub measurement: MeasurementSpec,
    /// Tolerances of the true robots.
    pub tolerances: Tolerances,
    /// Simulation settings.
    pub settings: SimSettings,
    /// Seconds per move.
    pub move_time: f64,
    /// Encoder quantum (joint units per count), 0 for none.
    pub encoder_resolution: f64,
}

impl CellSpec {
    /// Capsule radius per link: the description's `body.radius` of the joint
    /// the capsule starts at, else `measurement.link_radius`.
    pub fn radii(&self) -> Vec<f64> {
        self.nominal
            .joints
            .iter()
            .map(|j| {
                j.body
                    .and_then(|b| b.radius)
                    .unwrap_or(self.measurement.link_radius)
            })
            .collect()
    }

    /// The measuring set-up of robot `robot` (its own set-up error).
    pub fn measuring_setup(&self, robot: u64) -> MeasuringSetup {
        MeasuringSetup::new(&self.measurement, self.seed, robot, self.radii())
    }

    /// The measuring set-up of `robot`'s session `session` (1-based).
    pub fn measuring_setup_of_session(&self, robot: u64, session: u32) -> MeasuringSetup {
        MeasuringSetup::for_session(&self.measurement, self.seed, robot, self.radii(), session)
    }

    /// Motor values rounded to whole encoder counts (the servo holds
    /// counts); unchanged without an encoder resolution.
    pub fn quantised(&self, h: &[f64]) -> Vec<f64> {
        let mut h = h.to_vec();
        if self.encoder_resolution > 0.0 {
            for v in &mut h {
                *v = (*v / self.encoder_resolution).round() * self.encoder_resolution;
            }
        }
        h
    }
}

/// A settled true state.
#[derive(Debug, Clone, PartialEq)]
pub struct TruePose {
    /// Commanded motor values.
    pub h: Vec<f64>,
    /// True joint axis points (robot frame), for the lines of sight.
    pub links: Vec<Point3<f64>>,
    /// True measured points (robot frame).
    pub tools: Vec<Point3<f64>>,
    /// Per joint, the sign of its last commanded move before this state
    /// (0 before the first move): what the controller knows of the
    /// approach direction (the model's approach-direction terms).
    pub approach: Vec<f64>,
}

/// One true robot in its measuring cell.
pub struct Cell<'a> {
    spec: &'a CellSpec,
    /// Monte-Carlo index of the robot.
    pub index: u64,
    sim: SimRobot,
    setup: MeasuringSetup,
    noise: ChaCha8Rng,
    simulated: usize,
    /// The last commanded motor values and every joint's last move sign.
    last: Option<(Vec<f64>, Vec<f64>)>,
    truth_hash: String,
}

impl<'a> Cell<'a> {
    /// Robot `index` of `spec`: its truth drawn from (seed, index), its
    /// set-up error, and the measurement noise stream
    /// (seed, index, `measure.noise`).
    pub fn new(spec: &'a CellSpec, index: u64) -> Result<Cell<'a>> {
        Cell::with_noise(spec, index, "measure.noise")
    }

    /// Robot `index` measured in session `session` (1-based): session 1 is
    /// [`Cell::new`]; a later one has the instrument set up anew and its own
    /// noise stream (`measure.noise.s<k>`). The robot is the same.
    pub fn for_session(spec: &'a CellSpec, index: u64, session: u32) -> Result<Cell<'a>> {
        if session <= 1 {
            return Cell::new(spec, index);
        }
        let mut c = Cell::with_noise(spec, index, &format!("measure.noise.s{session}"))?;
        c.setup = spec.measuring_setup_of_session(index, session);
        Ok(c)
    }

    /// [`Cell::new`] with the measurement noise from stream `purpose`.
    pub fn with_noise(spec: &'a CellSpec, index: u64, purpose: &str) -> Result<Cell<'a>> {
        let truth = sample(
            spec.truth_nominal.as_ref().unwrap_or(&spec.nominal),
            &spec.tolerances,
            &spec.settings,
            spec.seed,
            index,
        );
        let setup = spec.measuring_setup(index);
        let truth_hash = fingerprint(&truth, &setup);
        Ok(Cell {
            spec,
            index,
            sim: SimRobot::new(truth.spec)?,
            setup,
            noise: seeds::rng(spec.seed, index, purpose),
            simulated: 0,
            last: None,
            truth_hash,
        })
    }

    /// A hash of this robot's drawn truth and its measuring set-up's error
    /// (the first 16 hex digits of the SHA-256 of their `Debug` text, which
    /// writes every `f64` in its shortest round-trip form): equal in two runs
    /// exactly when they drew the same robot in the same cell, so a
    /// regression check can pair their results robot by robot
    /// (`bench check`, docs/DESIGN.md §7). Drawn once, for session 1.
    pub fn truth_hash(&self) -> &str {
        &self.truth_hash
    }

    /// The measuring set-up.
    pub fn measuring_setup(&self) -> &MeasuringSetup {
        &self.setup
    }

    /// Moves and settles simulated so far.
    pub fn simulated(&self) -> usize {
        self.simulated
    }

    /// Moves the motors to `h` (used as given: whole counts already) in
    /// `duration` seconds and lets the robot settle; the settled true state.
    pub fn settle(&mut self, h: &[f64], duration: f64) -> Result<TruePose> {
        self.simulated += 1;
        let approach = match &self.last {
            Some((prev, dir)) => crate::model::approach::move_signs(prev, h, dir),
            None => vec![0.0; h.len()],
        };
        self.last = Some((h.to_vec(), approach.clone()));
        let s = self.sim.move_and_settle(h, duration)?;
        Ok(TruePose {
            h: h.to_vec(),
            links: self.sim.link_points(),
            tools: s.tools,
            approach,
        })
    }

    /// Measures a settled state with the cell's noise stream; `None` when the
    /// instrument sees none of its points. `line` numbers the observation.
    pub fn observe(&mut self, pose: &TruePose, line: usize) -> Option<Observation> {
        let points = self
            .setup
            .measure_points(&pose.links, &pose.tools, &mut self.noise);
        points.iter().any(|p| p.is_some()).then(|| Observation {
            q: pose.h.clone(),
            points,
            line,
            approach: pose.approach.clone(),
        })
    }

    /// Commands motor values `h` as the controller does (rounded to encoder
    /// counts, one move of the scenario's move time) and settles.
    pub fn visit(&mut self, h: &[f64]) -> Result<TruePose> {
        self.settle(&self.spec.quantised(h), self.spec.move_time)
    }

    /// Commands `h`, settles and measures: `Ok(None)` when nothing is seen,
    /// an error when the simulation fails.
    pub fn measure(&mut self, h: &[f64], line: usize) -> Result<Option<Observation>> {
        let pose = self.visit(h)?;
        Ok(self.observe(&pose, line))
    }

    /// Commands `h`, settles, and returns where point `k` truly is, in the
    /// measuring frame (the truth, for the positioning error of a
    /// compensated target).
    pub fn position(&mut self, h: &[f64], k: usize) -> Result<Point3<f64>> {
        let pose = self.visit(h)?;
        Ok(self.true_point(&pose, k))
    }

    /// Where point `k` of a settled state truly is (measuring frame).
    pub fn true_point(&self, pose: &TruePose, k: usize) -> Point3<f64> {
        self.setup.base.transform_point(&pose.tools[k])
    }
}

/// The first 16 hex digits of the SHA-256 of the truth's and the set-up's
/// `Debug` text ([`Cell::truth_hash`]).
fn fingerprint(truth: &crate::truth::sampler::TrueRobot, setup: &MeasuringSetup) -> String {
    let text = format!("{truth:?}\n{setup:?}");
    crate::helpers::sha256_hex(&[text.as_bytes()])[..16].to_string()
}
