//! Inputs that crashed, hung, exhausted memory or were
//! accepted but wrong. Each is refused with its key, or now right.

// Unsafe code, only for the counting global allocator, which hands every
// request on to the system's.
#![allow(unsafe_code)]

use cwa_scenario::Scenario;
use cwa_sim::{run, run_streaming, NullSink};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Counts the bytes live on the heap, and their peak.
struct Counting;
static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every request is handed on unchanged to the system allocator,
// which keeps `GlobalAlloc`'s contract; the counting allocates nothing.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's layout, under the caller's contract.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let now = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        // SAFETY: `p` came from `System.alloc` (above) with this layout.
        unsafe { System.dealloc(p, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

const BASE: &str = "name = \"t\"\n[path]\ncontrol_points = [[0.0, 0.0], [4.0, 0.0], [8.0, 2.0]]\n[start]\nx_m = 0.0\ny_m = 0.0\n";

fn error_of(text: &str) -> String {
    Scenario::parse(text, "s.toml", None)
        .map(|_| "accepted".to_string())
        .unwrap_or_else(|e| e.to_string())
}

#[test]
fn huge_coordinates_are_refused_by_key() {
    let cases = [
        (
            BASE.replace("[8.0, 2.0]", "[1e308, -1e308]"),
            "path.control_points[2][0]",
        ),
        (BASE.replace("y_m = 0.0", "y_m = 1.8e308"), "start.y_m"),
        (
            format!("{BASE}[world]\nobstacles = [{{ shape = \"circle\", x_m = 1e308, y_m = 0.0, radius_m = 1.0 }}]\n"),
            "world.obstacles[0].x_m",
        ),
        (
            format!("{BASE}[world]\nlines = [{{ name = \"t\", from = [0.0, 0.0], to = [1e300, 0.0] }}]\ntarget_line = \"t\"\n"),
            "world.lines[0]",
        ),
        // A path 1e155 long (its length overflowed to infinity).
        (
            BASE.replace("[8.0, 2.0]", "[9000.0, 9000.0]")
                .replace("[4.0, 0.0]", "[-9000.0, 9000.0]"),
            "accepted",
        ),
    ];
    for (text, want) in cases {
        let e = error_of(&text);
        assert!(e.contains(want), "want {want}: {e}");
    }
    let e = error_of(&BASE.replace("[8.0, 2.0]", "[1e155, 0.0]"));
    assert!(e.contains("path.control_points[2][0]"), "{e}");
}

#[test]
fn a_path_that_doubles_back_is_refused_as_a_cusp() {
    // Collinear, doubling back: the cusp lies between any sampling grid.
    let e = error_of(&BASE.replace("[8.0, 2.0]", "[1.3, 0.0]"));
    assert!(e.contains("cusp"), "{e}");
}

#[test]
fn rates_and_counts_are_bounded() {
    let e = error_of(&format!(
        "{BASE}[sim]\nduration_s = 3600.0\ndt_s = 0.00018\n"
    ));
    assert!(e.contains("sim.dt_s") && e.contains("steps"), "{e}");
    let e = error_of(&format!(
        "{BASE}[sensors]\ncount = 360\nspacing_deg = 1.0\nupdate_hz = 1e9\n"
    ));
    assert!(e.contains("sensors.update_hz"), "{e}");
    let e = error_of(&format!("{BASE}[sensors]\ncount = 100000\n"));
    assert!(e.contains("sensors.count"), "{e}");
    let e = error_of(&format!("{BASE}[sim]\nduration_s = 1e9\n"));
    assert!(e.contains("sim.duration_s"), "{e}");
}

#[test]
fn accepted_but_wrong_is_now_refused_or_right() {
    // [x, y, z]: z was dropped.
    let e = error_of(&BASE.replace("[8.0, 2.0]", "[8.0, 2.0, 5.0]"));
    assert!(
        e.contains("path.control_points") && e.contains("no z"),
        "{e}"
    );
    // NaN thresholds passed vacuously.
    let e = error_of(&format!(
        "{BASE}[expect]\nmax_abs_lateral_error_m_below = nan\n"
    ));
    assert!(e.contains("expect.max_abs_lateral_error_m_below"), "{e}");
    // Control characters reached the terminal raw.
    let e = error_of(&BASE.replace("name = \"t\"", "name = \"t\\u001b[2J\""));
    assert!(e.contains("name") && e.contains("control character"), "{e}");
    // A pentagram passed as convex.
    let e = error_of(&format!("{BASE}[world]\nobstacles = [{{ shape = \"polygon\", points = [[0.0, 1.0], [0.588, -0.809], [-0.951, 0.309], [0.951, 0.309], [-0.588, -0.809]] }}]\n"));
    assert!(e.contains("not convex"), "{e}");
}

#[test]
fn reached_end_needs_the_chair_there() {
    // Far beyond the end of the path, never moving: the desired point sits
    // at the end, the lateral error reads 0, but the chair is not there.
    let text = BASE
        .replace("x_m = 0.0", "x_m = 3000.0")
        .replace("y_m = 0.0", "y_m = 1.0")
        + "[input]\nkeyframes = [{ t_s = 0.0, fx = 0.0, fy = 0.0 }]\n[sim]\nduration_s = 1.0\n";
    let r = run(&Scenario::parse(&text, "far", None).unwrap()).unwrap();
    assert!(!r.summary.reached_end, "{:?}", r.summary);
    assert!(r.trace.rows[0].error_norm_m > 2900.0);
    // An empty expectation check fails rather than passes.
    let mut s = r.summary.clone();
    s.steps = 0;
    let expect: cwa_scenario::Expectations = toml::from_str("reached_end = false").unwrap();
    assert!(
        !s.failures(&expect).is_empty(),
        "an empty run checks nothing"
    );
}

#[test]
fn input_files_of_any_size_are_refused_before_reading() {
    let e = Scenario::load(std::path::Path::new("/dev/zero"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("/dev/zero") && e.contains("not a regular file"),
        "{e}"
    );
    let dir_guard = tempfile::Builder::new()
        .prefix("cwa-big-")
        .tempdir()
        .unwrap();
    let dir = dir_guard.path().to_path_buf();
    let big = dir.join("big.toml");
    let f = std::fs::File::create(&big).unwrap();
    f.set_len(cwa_scenario::files::MAX_INPUT_BYTES + 1).unwrap();
    let e = Scenario::load(&big).unwrap_err().to_string();
    assert!(e.contains("bytes"), "{e}");
}

#[test]
fn outputs_never_mix_two_runs_and_stray_staging_is_removed() {
    let dir_guard = tempfile::Builder::new()
        .prefix("cwa-mix-")
        .tempdir()
        .unwrap();
    let dir = dir_guard.path().join("out");
    std::fs::create_dir_all(dir.join(".cwa-staging-424242")).unwrap();
    std::fs::write(dir.join("sensors.csv"), "old").unwrap();
    let sc = Scenario::parse(&format!("{BASE}[sim]\nduration_s = 1.0\n"), "m", None).unwrap();
    let (_, out) = cwa_sim::simulate_into(&dir, &sc).unwrap();
    assert!(out.trace_csv.exists() && out.summary_json.exists() && out.trajectory_png.exists());
    assert!(
        !dir.join("sensors.csv").exists(),
        "an old sensors.csv is not left beside the new run"
    );
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(left.iter().all(|n| !n.starts_with('.')), "{left:?}");
}

/// A day at 100 Hz (8.64 million steps), streamed: the heap stays far
/// below what holding the trace would take (≈ 2 GB).
#[test]
fn a_24_hour_run_at_100_hz_runs_in_bounded_memory() {
    let text = "name = \"day\"\n[path]\ncontrol_points = [[0.0, 0.0], [50.0, 0.0], [100.0, 0.0]]\n[start]\nx_m = 50.0\ny_m = 0.2\n[input]\nkeyframes = [{ t_s = 0.0, fx = 0.0, fy = 0.0 }]\n[sim]\nduration_s = 86400.0\ndt_s = 0.01\n";
    let sc = Scenario::parse(text, "day", None).unwrap();
    assert_eq!(sc.steps(), 8_640_000);
    assert!(
        run(&sc).is_err(),
        "too long to hold in memory: refused, not swallowed"
    );
    let before = LIVE.load(Ordering::Relaxed);
    PEAK.store(before, Ordering::Relaxed);
    let out = run_streaming(&sc, &mut NullSink).unwrap();
    let peak = PEAK.load(Ordering::Relaxed) - before;
    assert_eq!(out.summary.steps, 8_640_000);
    assert!(peak < 8 << 20, "peak heap growth {peak} bytes");
}
