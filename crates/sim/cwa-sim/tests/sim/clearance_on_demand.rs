//! A sink that declines the clearance ([`TraceSink::wants_clearance`])
//! gets the rows of a full run, only without `min_clearance_m`: the
//! collision flag from the plant's contact test is the clearance's.

use cwa_scenario::Scenario;
use cwa_sim::{run, run_streaming, SimError, TraceRow, TraceSink};
use std::path::Path;

fn example(name: &str) -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../../examples/scenarios")
            .join(name),
    )
    .unwrap()
}

/// Keeps every row; wants the clearance of every third only.
#[derive(Default)]
struct EveryThird {
    rows: Vec<TraceRow>,
}

impl TraceSink for EveryThird {
    fn row(&mut self, row: &TraceRow) -> Result<(), SimError> {
        self.rows.push(row.clone());
        Ok(())
    }
    fn wants_clearance(&self) -> bool {
        self.rows.len() % 3 == 0
    }
}

/// The row as text: every value in its shortest round-trip form, so that
/// equal texts are equal values, NaN (no target line, a wheel at rest)
/// included.
fn text(row: &TraceRow) -> String {
    format!("{row:?}")
}

/// The rows of `scenario` in full and with the clearance declined on two
/// rows of three: equal but for the declined clearances (NaN). Returns the
/// full rows.
fn same_rows_but_the_clearance(scenario: &Scenario) -> Vec<TraceRow> {
    let full = run(scenario).unwrap().trace.rows;
    let mut sink = EveryThird::default();
    run_streaming(scenario, &mut sink).unwrap();
    assert_eq!(sink.rows.len(), full.len());
    for (k, (a, b)) in full.iter().zip(&sink.rows).enumerate() {
        if k % 3 == 0 {
            assert_eq!(text(a), text(b), "row {k} (clearance wanted)");
        } else {
            assert!(b.min_clearance_m.is_nan(), "row {k}: not measured");
            let measured = TraceRow {
                min_clearance_m: a.min_clearance_m,
                ..b.clone()
            };
            assert_eq!(text(a), text(&measured), "row {k} (clearance declined)");
        }
    }
    full
}

#[test]
fn declining_the_clearance_keeps_every_other_field_through_a_collision() {
    // The bin moved onto the path: the chair runs into it.
    let text = example("08_obstacle_before_doorway.toml")
        .replace("y_m = 0.45, radius_m = 0.3", "y_m = 0.0, radius_m = 0.3")
        .replace("fy = -7.0", "fy = 0.0");
    let sc = Scenario::parse(&text, "08-bin-on-path", None).unwrap();
    let rows = same_rows_but_the_clearance(&sc);
    let hits = rows.iter().filter(|r| r.collided).count();
    assert!(hits > 0, "the chair meets the bin");
    assert!(hits < rows.len(), "and is clear before");
}

#[test]
fn declining_the_clearance_keeps_every_other_field_in_the_lab_and_the_ward() {
    for name in [
        "08_obstacle_before_doorway.toml",
        "09_lab_task.toml",
        "10_ward_map.toml",
    ] {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../examples/scenarios");
        let sc = Scenario::parse(&example(name), name, Some(&dir)).unwrap();
        let rows = same_rows_but_the_clearance(&sc);
        assert!(rows.iter().any(|r| r.min_clearance_m.is_finite()), "{name}");
    }
}
