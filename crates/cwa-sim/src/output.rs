//! Writing a run's outputs to a directory, and checking expectations.

use crate::error::SimError;
use crate::files::write_atomic;
use crate::plot::plot_trajectory;
use crate::run::RunResult;
use crate::scenario::{Expectations, Scenario};
use crate::summary::Summary;
use std::path::{Path, PathBuf};

/// The files a run writes.
#[derive(Debug, Clone)]
pub struct Outputs {
    /// `DIR/trace.csv`.
    pub trace_csv: PathBuf,
    /// `DIR/summary.json`.
    pub summary_json: PathBuf,
    /// `DIR/trajectory.png`.
    pub trajectory_png: PathBuf,
}

/// Writes `trace.csv`, `summary.json` and `trajectory.png` into `dir`
/// (created if missing), each atomically.
pub fn write_outputs(
    dir: &Path,
    scenario: &Scenario,
    result: &RunResult,
) -> Result<Outputs, SimError> {
    std::fs::create_dir_all(dir).map_err(|source| SimError::Io {
        path: dir.display().to_string(),
        source,
    })?;
    let out = Outputs {
        trace_csv: dir.join("trace.csv"),
        summary_json: dir.join("summary.json"),
        trajectory_png: dir.join("trajectory.png"),
    };
    write_atomic(&out.trace_csv, result.trace.to_csv().as_bytes())?;
    let json = serde_json::to_string_pretty(&result.summary).map_err(|e| SimError::Io {
        path: out.summary_json.display().to_string(),
        source: std::io::Error::other(e),
    })?;
    write_atomic(&out.summary_json, format!("{json}\n").as_bytes())?;
    plot_trajectory(
        &out.trajectory_png,
        &scenario.name,
        &scenario.path,
        &result.trace,
        Some(&scenario.world),
    )?;
    if let Some(log) = &result.sensors {
        write_atomic(&dir.join("sensors.csv"), log.to_csv().as_bytes())?;
    }
    Ok(out)
}

impl Expectations {
    /// The expectations `summary` fails, as readable sentences (empty if all hold).
    pub fn failures(&self, s: &Summary) -> Vec<String> {
        let mut f = Vec::new();
        if let Some(want) = self.reached_end {
            if s.reached_end != want {
                f.push(format!(
                    "reached_end is {} (expected {want})",
                    s.reached_end
                ));
            }
        }
        if let Some(b) = self.final_abs_lateral_error_m_below {
            if s.final_lateral_error_m.abs() >= b {
                f.push(format!(
                    "|final_lateral_error_m| = {:.4} is not below {b}",
                    s.final_lateral_error_m.abs()
                ));
            }
        }
        if let Some(b) = self.max_abs_lateral_error_m_below {
            if s.max_abs_lateral_error_m >= b {
                f.push(format!(
                    "max_abs_lateral_error_m = {:.4} is not below {b}",
                    s.max_abs_lateral_error_m
                ));
            }
        }
        if let Some(b) = self.max_abs_lateral_error_m_above {
            if s.max_abs_lateral_error_m <= b {
                f.push(format!(
                    "max_abs_lateral_error_m = {:.4} is not above {b}",
                    s.max_abs_lateral_error_m
                ));
            }
        }
        if let Some(n) = self.singular_steps_at_least {
            if s.singular_steps < n {
                f.push(format!(
                    "singular_steps = {} is fewer than {n}",
                    s.singular_steps
                ));
            }
        }
        if let Some(n) = self.singular_steps_at_most {
            if s.singular_steps > n {
                f.push(format!(
                    "singular_steps = {} is more than {n}",
                    s.singular_steps
                ));
            }
        }
        if let Some(n) = self.singular_entries_at_most {
            if s.singular_entries > n {
                f.push(format!(
                    "singular_entries = {} is more than {n}",
                    s.singular_entries
                ));
            }
        }
        if let Some(d) = self.danger {
            if (s.danger_steps > 0) != d {
                f.push(format!(
                    "danger = {d} expected, but the chair was in danger for {} steps",
                    s.danger_steps
                ));
            }
        }
        if let Some(b) = self.backward_distance_m_above {
            if s.backward_distance_m <= b {
                f.push(format!(
                    "backward_distance_m = {:.3} is not above {b}",
                    s.backward_distance_m
                ));
            }
        }
        if let Some([lo, hi]) = self.final_lateral_error_m_between {
            if !(lo..=hi).contains(&s.final_lateral_error_m) {
                f.push(format!(
                    "final_lateral_error_m = {:.4} is not in [{lo}, {hi}]",
                    s.final_lateral_error_m
                ));
            }
        }
        if let Some(want) = self.collided {
            if s.collided != want {
                f.push(format!(
                    "collided is {} (expected {want}){}",
                    s.collided,
                    s.first_collision_t_s
                        .map_or(String::new(), |t| format!(", first at {t:.2} s"))
                ));
            }
        }
        if let Some(b) = self.min_clearance_m_above {
            match s.min_clearance_m {
                Some(m) if m > b => {}
                m => f.push(format!("min_clearance_m = {m:?} is not above {b}")),
            }
        }
        if let Some(b) = self.final_front_to_target_m_below {
            match s.final_front_to_target_m {
                Some(d) if d < b => {}
                d => f.push(format!("final_front_to_target_m = {d:?} is not below {b}")),
            }
        }
        if s.invalid_steps > 0 {
            f.push(format!("{} steps had invalid input", s.invalid_steps));
        }
        f
    }
}
