//! What pose planning needs of a scenario — the nominal model, the cell (its
//! instrument, for visibility; the link radius), the `[poses]` section, the
//! rank tolerance, and the scenario's name, file and content hash (for
//! messages and the plan cache) — so that `plan/` depends on this and not
//! on the whole scenario. A [`Scenario`] converts into one.

use crate::cell::CellSpec;
use crate::model::KinematicModel;
use crate::scenario::{Poses, Scenario};
use std::path::Path;

/// The planning specification (borrowed from a scenario).
#[derive(Clone)]
pub struct PlanSpec<'a> {
    /// The scenario's name (the plan cache's entries).
    pub name: &'a str,
    /// The scenario file (messages).
    pub file: &'a Path,
    /// The nominal model the poses are planned on.
    pub model: &'a KinematicModel,
    /// The virtual cell (instrument, link radius).
    pub cell: &'a CellSpec,
    /// The `[poses]` section (counts, seed, selection, floor).
    pub poses: Poses,
    /// Pseudo-rank tolerance of the pool's identifiable parameters.
    pub rank_tolerance: f64,
    /// SHA-256 of the scenario and its robot (the plan cache's key).
    pub content_hash: &'a str,
}

impl<'a> PlanSpec<'a> {
    /// The specification of plan `plan` of a run: plan 0 is this one, plan
    /// k > 0 has its own planning seed ([`crate::seeds::plan_seed`]), as
    /// [`Scenario::for_plan`].
    pub fn for_plan(&self, plan: usize) -> PlanSpec<'a> {
        let mut s = self.clone();
        s.poses.seed = crate::seeds::plan_seed(self.poses.seed, plan);
        s
    }
}

impl<'a> From<&'a Scenario> for PlanSpec<'a> {
    fn from(sc: &'a Scenario) -> Self {
        PlanSpec {
            name: &sc.name,
            file: &sc.file,
            model: &sc.model,
            cell: &sc.cell,
            poses: sc.poses.clone(),
            rank_tolerance: sc.identify.rank_tolerance,
            content_hash: &sc.content_hash,
        }
    }
}

impl<'a> From<&PlanSpec<'a>> for PlanSpec<'a> {
    fn from(s: &PlanSpec<'a>) -> Self {
        s.clone()
    }
}
