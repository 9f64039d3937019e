//! The bench (`bench run`): Monte-Carlo accuracy tables of a scenario — pose
//! planning, one task per true robot, identification of every code,
//! verification, off-line compensation, the summary (rendered in `report/`).

pub mod check;
pub mod jobs;
pub mod merge;
pub mod merge_group;
pub mod paired;
pub(crate) mod progress;
pub mod raw;
pub mod robot;
pub mod run;
pub mod shard;
pub(crate) mod table;
pub(crate) mod uncertainty;
