//! Input and output: measurement CSV files, the data CSV `bench simulate`
//! writes, all-or-nothing output sets and the run's output lock (what the
//! files say is rendered in `report/`).

pub mod count;
pub(crate) mod dataset_csv;
pub mod measurements;
pub(crate) mod output_lock;
pub mod output_set;
