//! Proptest-driven fuzzing of the scenario, path-file and
//! preset-file parsers and of `Controller::step`.
//!
//! Each target takes a corpus (the example files), mutates it (bytes,
//! numbers swapped for extremes such as `1e308`, `nan`, `-0`, `inf`, lines
//! dropped or doubled, keys inserted from a dictionary) and checks that the
//! code under test never panics, never hangs (runs are capped), and that
//! whatever it accepts gives finite results. In CI each target runs a
//! fixed number of cases; for a long run, give the seconds per target:
//!
//! ```sh
//! CWA_FUZZ_SECONDS=600 cargo test --release -p cwa-sim --test sim fuzz:: -- --nocapture --test-threads 2
//! ```
//!
//! Each target prints how many cases it ran.

use cwa_control::{preset, Controller, Mode, Pose2, StickInput, PRESET_NAMES};
use cwa_path::{GuidePath, PathFile, PathFormat, Vec2};
use cwa_scenario::controller_table::apply_overrides;
use cwa_scenario::ControllerSection;
use cwa_scenario::Scenario;
use cwa_sim::{run_streaming, NullSink};
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use std::path::Path;
use std::time::{Duration, Instant};

/// Cases a target runs in CI (when `CWA_FUZZ_SECONDS` is not set).
const CI_CASES: u64 = 300;

/// Runs `test` on values of `strategy` until `CWA_FUZZ_SECONDS` have passed
/// (or [`CI_CASES`] cases without it), with a fixed seed; panics with the
/// failing input on the first failure. Returns the number of cases run.
fn fuzz<S: Strategy>(
    name: &str,
    strategy: S,
    test: impl Fn(S::Value) -> Result<(), TestCaseError>,
) -> u64
where
    S::Value: std::fmt::Debug,
{
    let seconds: Option<u64> = std::env::var("CWA_FUZZ_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok());
    let deadline = seconds.map(|s| Instant::now() + Duration::from_secs(s));
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &[7u8; 32]);
    let mut runner = TestRunner::new_with_rng(
        Config {
            failure_persistence: None,
            ..Config::default()
        },
        rng,
    );
    let mut n = 0u64;
    loop {
        let done = match deadline {
            Some(d) => Instant::now() >= d,
            None => n >= CI_CASES,
        };
        if done {
            break;
        }
        let tree = strategy
            .new_tree(&mut runner)
            .unwrap_or_else(|e| panic!("{name}: cannot generate: {e}"));
        let value = tree.current();
        let shown = format!("{value:?}");
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| test(value)));
        match outcome {
            Ok(Ok(())) => {}
            Ok(Err(e)) => panic!("{name}: case {n} failed: {e}\ninput: {shown}"),
            Err(_) => panic!("{name}: case {n} panicked\ninput: {shown}"),
        }
        n += 1;
    }
    println!("fuzz {name}: {n} cases");
    n
}

/// The example files of a kind, as text.
fn corpus(dir: &str, ext: &str) -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../..")
        .join(dir);
    let mut v: Vec<String> = std::fs::read_dir(root)
        .map(|d| {
            d.flatten()
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|e| e == ext))
                .filter_map(|p| std::fs::read_to_string(p).ok())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// Values that broke things before and their neighbours.
const EXTREMES: [&str; 14] = [
    "1e308",
    "-1e308",
    "1.8e308",
    "nan",
    "inf",
    "-inf",
    "-0.0",
    "0",
    "1e-300",
    "1e155",
    "9007199254740993",
    "-1",
    "3600",
    "0.00018",
];

/// Keys and tables to insert.
const DICTIONARY: [&str; 16] = [
    "\n[controller]\ngains = { p = 1e308 }\n",
    "\n[controller.singular]\nguard = false\n",
    "\n[sim]\ndt_s = 0.0001\n",
    "\n[sensors]\ncount = 360\nupdate_hz = 1000\n",
    "\n[world]\nobstacles = [{ shape = \"polygon\", points = [[0,1],[0.5,-0.8],[-0.9,0.3],[0.9,0.3],[-0.5,-0.8]] }]\n",
    "\n[expect]\nreached_end = true\n",
    "\n[chair]\nwheel_max_mps = 0.01\n",
    "\n[controller]\ndesired_point = { source = \"integrated\", reset_every_n = 1 }\n",
    "\n[controller]\nlaw = \"samson\"\n",
    "\n[controller]\nmode = \"auto\"\n",
    "[[0.0, 0.0, 0.0]]",
    "\"\\u0007\"",
    "= [",
    "{ t_s = 1e308, fx = nan, fy = inf }",
    "\n[disturbance]\ncurvature_sigma_per_m = 100\n",
    "\n[footprint]\nlength_m = 9.99\n",
];

#[derive(Debug, Clone)]
enum Edit {
    /// Replace the number at the k-th numeric token with an extreme.
    Number(usize, usize),
    /// Insert a dictionary entry at a byte position.
    Insert(usize, usize),
    /// Drop a line.
    DropLine(usize),
    /// Double a line.
    DoubleLine(usize),
    /// Overwrite a byte with a printable one.
    Byte(usize, u8),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        4 => (any::<usize>(), 0..EXTREMES.len()).prop_map(|(a, b)| Edit::Number(a, b)),
        2 => (any::<usize>(), 0..DICTIONARY.len()).prop_map(|(a, b)| Edit::Insert(a, b)),
        1 => any::<usize>().prop_map(Edit::DropLine),
        1 => any::<usize>().prop_map(Edit::DoubleLine),
        1 => (any::<usize>(), 32u8..127).prop_map(|(a, b)| Edit::Byte(a, b)),
    ]
}

fn apply(text: &str, edits: &[Edit]) -> String {
    let mut s = text.to_string();
    for e in edits {
        match *e {
            Edit::Number(k, v) => {
                let spans: Vec<(usize, usize)> = number_spans(&s);
                if let Some(&(a, b)) = spans.get(k % spans.len().max(1)) {
                    s.replace_range(a..b, EXTREMES[v]);
                }
            }
            Edit::Insert(at, d) => {
                let mut i = at % (s.len() + 1);
                while !s.is_char_boundary(i) {
                    i -= 1;
                }
                s.insert_str(i, DICTIONARY[d]);
            }
            Edit::DropLine(k) | Edit::DoubleLine(k) => {
                let mut lines: Vec<&str> = s.lines().collect();
                if !lines.is_empty() {
                    let i = k % lines.len();
                    if matches!(e, Edit::DropLine(_)) {
                        lines.remove(i);
                    } else {
                        lines.insert(i, lines[i]);
                    }
                }
                s = lines.join("\n");
            }
            Edit::Byte(at, b) => {
                let mut bytes = s.into_bytes();
                if !bytes.is_empty() {
                    let i = at % bytes.len();
                    bytes[i] = b;
                }
                s = String::from_utf8_lossy(&bytes).into_owned();
            }
        }
    }
    s
}

/// Byte ranges of numeric tokens.
fn number_spans(s: &str) -> Vec<(usize, usize)> {
    let b = s.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts =
            b[i].is_ascii_digit() || (b[i] == b'-' && i + 1 < b.len() && b[i + 1].is_ascii_digit());
        let prev_ok = i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        if starts && prev_ok {
            let a = i;
            i += 1;
            while i < b.len()
                && (b[i].is_ascii_digit() || matches!(b[i], b'.' | b'e' | b'E' | b'-' | b'+'))
            {
                i += 1;
            }
            out.push((a, i));
        } else {
            i += 1;
        }
    }
    out
}

/// Whatever a run accepted, its summary is finite.
fn summary_finite(s: &cwa_sim::Summary) -> bool {
    [
        s.duration_s,
        s.distance_m,
        s.backward_distance_m,
        s.final_lateral_error_m,
        s.max_abs_lateral_error_m,
        s.final_s_d_m,
        s.path_length_m,
    ]
    .iter()
    .all(|v| v.is_finite())
}

#[test]
fn fuzz_the_scenario_parser_and_the_run() {
    let seeds = corpus("examples/scenarios", "toml");
    assert!(!seeds.is_empty());
    let n = seeds.len();
    fuzz(
        "scenario",
        (0..n, prop::collection::vec(edit(), 1..6)),
        |(i, edits)| {
            let text = apply(&seeds[i], &edits);
            if let Ok(sc) = Scenario::parse(&text, "fuzz.toml", None) {
                // Bounded: at most 3 000 steps are run of what is accepted.
                if sc.steps() <= 3_000 {
                    let out = run_streaming(&sc, &mut NullSink)
                        .map_err(|e| TestCaseError::fail(format!("accepted, then failed: {e}")))?;
                    prop_assert!(summary_finite(&out.summary), "{:?}", out.summary);
                }
            }
            Ok(())
        },
    );
}

#[test]
fn fuzz_the_path_file_parser() {
    let toml_seed = "name = \"corridor\"\ncontrol_points = [[0.0, 0.0], [4.0, 0.0], [8.0, 2.0], [12.0, 2.0], [12.0, 9.0]]\n";
    let json_seed = "{\"name\": \"loop\", \"control_points\": [[0.0, 0.0], [5.0, 0.0], [5.0, 5.0], [0.0, 5.0], [0.0, 0.5]]}";
    fuzz(
        "path file",
        (any::<bool>(), prop::collection::vec(edit(), 1..6)),
        |(json, edits)| {
            let (seed, format) = if json {
                (json_seed, PathFormat::Json)
            } else {
                (toml_seed, PathFormat::Toml)
            };
            let text = apply(seed, &edits);
            if let Ok(pf) = PathFile::parse(&text, format) {
                if let Ok(path) = pf.to_guide_path() {
                    let len = path.length_m();
                    if len.is_finite() && len < 1e5 {
                        for i in 0..=20 {
                            let p = path.sample(len * i as f64 / 20.0);
                            prop_assert!(
                                p.position_in_world.x.is_finite() && p.curvature_per_m.is_finite()
                            );
                            let q = path.nearest_global(p.position_in_world + Vec2::new(0.3, -0.2));
                            prop_assert!(q.s_m.is_finite());
                        }
                    }
                }
            }
            Ok(())
        },
    );
}

#[test]
fn fuzz_the_preset_file_parser() {
    let seed = "preset = \"thesis-h2\"\n[gains]\np = 100.005\nd = 14.178\n[elastic]\nbeta = 5.0\n[singular]\nhalf_width_deg = 10.0\nguard = true\n";
    fuzz(
        "preset file",
        prop::collection::vec(edit(), 1..6),
        |edits| {
            let text = apply(seed, &edits);
            if let Ok(c) = toml::from_str::<ControllerSection>(&text) {
                if let Ok(pre) = preset(&c.preset) {
                    if let Ok(p) = apply_overrides(&pre.epc, &c.overrides, "fuzz") {
                        prop_assert!(p.validate().is_ok(), "accepted but invalid: {p:?}");
                    }
                }
            }
            Ok(())
        },
    );
}

/// Any f64, extremes and non-finite values included.
fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -20.0f64..20.0,
        1 => prop::num::f64::ANY,
        1 => prop::sample::select(vec![f64::NAN, f64::INFINITY, -f64::INFINITY, 1e308, -1e308, 0.0, -0.0, 1e-300]),
    ]
}

#[test]
fn fuzz_controller_step() {
    let paths: Vec<GuidePath> = [
        vec![[0.0, 0.0], [10.0, 0.0]],
        vec![[0.0, 0.0], [4.0, 0.0], [8.0, 2.0], [12.0, 2.0]],
        vec![[0.0, 0.0], [5.0, 0.0], [5.0, 5.0], [0.0, 5.0], [0.0, 0.5]],
        vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.5, 1.0]],
    ]
    .iter()
    .map(|p| GuidePath::from_xy(p).unwrap())
    .collect();
    fuzz(
        "controller step",
        (
            0..paths.len(),
            0..PRESET_NAMES.len(),
            0usize..4,
            0usize..4,
            prop::collection::vec(
                (
                    wild(),
                    wild(),
                    wild(),
                    wild(),
                    wild(),
                    prop_oneof![9 => Just(0.01), 1 => wild()],
                ),
                1..300,
            ),
        ),
        |(pi, name_i, law_i, mode_i, steps)| {
            let pre = preset(PRESET_NAMES[name_i]).unwrap();
            let mut epc = pre.epc;
            epc.law = [
                cwa_control::Law::Epc,
                cwa_control::Law::Brent,
                cwa_control::Law::Nonlinear,
                cwa_control::Law::Samson,
            ][law_i];
            let mode = [Mode::Free, Mode::Constrained, Mode::Elastic, Mode::Auto][mode_i];
            let path = std::sync::Arc::new(paths[pi].clone());
            let mut c =
                Controller::new(path, epc, pre.limits, mode, Pose2::new(0.5, 0.2, 0.1)).unwrap();
            for (x, y, h, fx, fy, dt) in steps {
                let r = c.step(Pose2::new(x, y, h), StickInput::new(fx, fy), dt);
                prop_assert!(
                    r.command.v_mps.is_finite() && r.command.omega_radps.is_finite(),
                    "{r:?}"
                );
                prop_assert!(r.command.v_mps.abs() <= pre.limits.v_max_mps + 1e-12);
                prop_assert!(r.command.omega_radps.abs() <= pre.limits.omega_max_radps + 1e-12);
                prop_assert!(
                    r.lambda.is_finite()
                        && r.wheels.left_mps.is_finite()
                        && r.wheels.right_mps.is_finite()
                );
            }
            Ok(())
        },
    );
}
