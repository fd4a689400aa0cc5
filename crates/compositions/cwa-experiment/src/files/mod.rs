//! A run's files: their names, `trials.csv`, `scene.json`,
//! `traces.parquet`, where the traces are, and a person's trials filed.

pub mod filing;
pub mod run_files;
pub mod scene_file;
pub mod traces_file;
pub mod trial_traces;
pub mod trials_table;
