//! The `cwa` binary, run as a user would.

use std::path::{Path, PathBuf};

use crate::support;
use crate::support::{cwa, repo};

fn temp_dir(name: &str) -> support::Scratch {
    support::Scratch::new("cli", name)
}

#[test]
fn sim_writes_trace_summary_and_plot() {
    let out = temp_dir("sim");
    let scenario = repo().join("examples/scenarios/03_obstacle_deviation.toml");
    let o = cwa()
        .arg("sim")
        .arg(&scenario)
        .arg("--out")
        .arg(&out)
        .arg("--check")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("trace.csv") && stdout.contains("expectations: all hold"),
        "{stdout}"
    );
    let csv = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with("t_s,x_m,y_m,heading_rad,v_mps,omega_radps,s_d_m,lateral_error_m,lambda,fx,fy,mode,singular,saturated"));
    let cols = header.split(',').count();
    assert!(csv.lines().skip(1).all(|l| l.split(',').count() == cols));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for key in [
        "duration_s",
        "distance_m",
        "final_lateral_error_m",
        "max_abs_lateral_error_m",
        "singular_steps",
        "reached_end",
    ] {
        assert!(summary.get(key).is_some(), "summary lacks {key}");
    }
    assert_eq!(summary["reached_end"], serde_json::Value::Bool(true));
    let png = std::fs::read(out.join("trajectory.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(png.len() > 10_000);
    // No temporary files left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn bad_scenario_exits_non_zero_naming_file_and_key() {
    let dir = temp_dir("bad");
    let f = dir.join("bad.toml");
    std::fs::write(&f, "name = \"x\"\n[path]\ncontrol_points = [[0.0, 0.0], [3.0, 0.0]]\n[start]\nx_m = 0.0\ny_m = 0.0\n[controller]\nelastic = { beta = -2.0 }\n").unwrap();
    let o = cwa()
        .arg("sim")
        .arg(&f)
        .arg("--out")
        .arg(dir.join("o"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad.toml") && err.contains("controller.elastic.beta") && err.contains("-2"),
        "{err}"
    );
    assert!(
        !dir.join("o").exists(),
        "nothing written for a bad scenario"
    );

    std::fs::write(&f, "name = \"x\"\n[path]\ncontrol_points = [[0.0, 0.0], [3.0, 0.0]]\n[start]\nx_m = 0.0\ny_m = 0.0\n[sim]\nspeed = 3\n").unwrap();
    let o = cwa().arg("sim").arg(&f).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("sim.speed") && err.contains("unknown field"),
        "{err}"
    );

    let o = cwa()
        .arg("sim")
        .arg(dir.join("missing.toml"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("missing.toml"), "{err}");
}

#[test]
fn failed_expectations_exit_non_zero() {
    let dir = temp_dir("expect");
    let f = dir.join("e.toml");
    std::fs::write(
        &f,
        "name = \"x\"\n[path]\ncontrol_points = [[0.0, 0.0], [3.0, 0.0]]\n[start]\nx_m = 0.0\ny_m = 0.0\n[input]\nkeyframes = [{ t_s = 0.0, fx = 10.0, fy = 0.0 }]\n[sim]\nduration_s = 2.0\n[expect]\nreached_end = true\n",
    )
    .unwrap();
    let o = cwa()
        .arg("sim")
        .arg(&f)
        .arg("--out")
        .arg(dir.join("o"))
        .arg("--check")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("reached_end"), "{err}");
}

#[test]
fn help_documents_the_scenario_format() {
    let o = cwa().args(["sim", "--help"]).output().unwrap();
    let help = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success());
    for word in [
        "SCENARIO FORMAT",
        "[path]",
        "[start]",
        "[controller]",
        "keyframes",
        "thesis-ch3",
        "half_width_deg",
        "trace.csv",
    ] {
        assert!(help.contains(word), "help lacks {word}");
    }
}

#[test]
fn demo_writes_its_outputs_and_says_where() {
    let dir = temp_dir("demo");
    let o = cwa().arg("demo").current_dir(&dir).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("out/demo/trajectory.png"), "{stdout}");
    assert!(dir.join("out/demo/trace.csv").exists());
}

/// With no subcommand, `cwa` is the live system with its GUI on
/// the simulated chair (the README's first command): it prints the GUI's
/// address, serves the page, and stops cleanly on SIGTERM. Skipped, with
/// the reason, when the default ports are taken on this machine.
#[test]
fn no_subcommand_serves_the_gui() {
    use std::io::{BufRead, BufReader};
    for port in [7420, 8080] {
        if std::net::TcpListener::bind(("127.0.0.1", port)).is_err() {
            eprintln!("skipped: port {port} is in use here");
            return;
        }
    }
    let dir = temp_dir("main-job");
    let child = cwa()
        .current_dir(&dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Stopped even when an assertion fails.
    let mut child = support::Proc(child);
    let mut out = BufReader::new(child.0.stdout.take().unwrap());
    let mut lines = String::new();
    for _ in 0..3 {
        out.read_line(&mut lines).unwrap();
    }
    // The address to open, with the run's token, as Jupyter prints it.
    let open = lines
        .lines()
        .find_map(|l| l.strip_prefix("open http://127.0.0.1:8080/?token="))
        .unwrap_or_else(|| panic!("no open line: {lines}"));
    assert!(open.len() >= 32, "{open}");
    let page = support::request(
        "127.0.0.1:8080",
        "GET",
        &format!("/?token={open}"),
        &[],
        None,
    );
    assert!(
        page.status == 200 && page.body.contains("id=\"display\""),
        "{page:?}"
    );
    assert!(!page.headers.contains("set-cookie"), "no cookie: {page:?}");
    let state = support::state("127.0.0.1:8080", open);
    assert!(state["cycle"].is_u64(), "{state}");
    std::process::Command::new("kill")
        .args(["-TERM", &child.0.id().to_string()])
        .status()
        .unwrap();
    assert!(
        child.finish().success(),
        "SIGTERM ends the main job with exit 0"
    );
    assert!(
        dir.join("out/sessions").is_dir(),
        "the session was recorded"
    );
}

#[test]
fn compare_writes_a_report_with_figures() {
    let dir = temp_dir("compare");
    let o = cwa()
        .args(["compare", "fig4-3", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("fig4-3 (thesis): 4 of 4 claims hold") && stdout.contains("REPORT.md"),
        "{stdout}"
    );
    assert!(
        dir.join("REPORT.md").exists()
            && dir.join("fig4-3-thesis.png").exists()
            && dir.join("fig4-3-chair.png").exists()
    );
    let f = dir.join("c.toml");
    std::fs::write(&f, "comparison = \"samson\"\nsettings = [\"chair\"]\n").unwrap();
    let o = cwa()
        .arg("compare")
        .arg("--file")
        .arg(&f)
        .arg("--out")
        .arg(dir.join("o"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::write(&f, "comparison = \"fig9\"\n").unwrap();
    let o = cwa().arg("compare").arg("--file").arg(&f).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("fig9"), "{err}");
}

/// `--strict` gates on the claims: eq. 3.26 with the thesis's formulation
/// is about 2 % off on arcs (docs/COMPARISONS.md), so the thesis setting of
/// `eq3-26` has a claim that does not hold. By default the run reports it
/// and exits 0; with `--strict` it prints the same report, then exits 1
/// naming that claim. Every claim of `fig4-3` holds, so it passes strict.
#[test]
fn compare_strict_exits_1_naming_the_claims_that_do_not_hold() {
    let dir = temp_dir("strict");
    let run = |name: &str, strict: bool| {
        cwa()
            .args(["compare", name, "--settings", "thesis", "--out"])
            .arg(&dir)
            .args(strict.then_some("--strict"))
            .output()
            .unwrap()
    };
    let default = run("eq3-26", false);
    let stdout = String::from_utf8_lossy(&default.stdout).to_string();
    assert!(
        default.status.success(),
        "{}",
        String::from_utf8_lossy(&default.stderr)
    );
    // The claims that do not hold, as the report lists them.
    let failing: Vec<&str> = stdout
        .lines()
        .filter_map(|l| l.strip_prefix("  does not hold: "))
        .map(|l| l.split(" (").next().unwrap())
        .collect();
    assert!(!failing.is_empty(), "{stdout}");
    let strict = run("eq3-26", true);
    assert_eq!(strict.status.code(), Some(1));
    assert_eq!(
        String::from_utf8_lossy(&strict.stdout),
        stdout,
        "the same report"
    );
    let err = String::from_utf8_lossy(&strict.stderr);
    assert!(
        err.contains(&format!("{} of 4 claims do not hold", failing.len())),
        "{err}"
    );
    for claim in failing {
        assert!(
            err.contains(&format!("eq3-26 (thesis): {claim}")),
            "{claim}: {err}"
        );
    }
    let passing = run("fig4-3", true);
    assert!(
        passing.status.success(),
        "{}",
        String::from_utf8_lossy(&passing.stderr)
    );
}

#[test]
fn tune_h2_prints_the_thesis_gains_and_writes_a_preset_sim_accepts() {
    let dir = temp_dir("tune");
    let preset = dir.join("h2.toml");
    let o = cwa()
        .args(["tune", "h2", "--epsilon", "0.01", "--write"])
        .arg(&preset)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("P = 100.005 I, D = 14.178 I"), "{stdout}");
    assert!(
        stdout.contains("0.1418")
            && stdout.contains("0.0014")
            && stdout.contains("H2 norm")
            && stdout.contains("damping ratio")
    );
    let scenario = dir.join("s.toml");
    std::fs::write(&scenario, "name = \"h2\"\n[path]\ncontrol_points = [[0.0, 0.0], [10.0, 0.0]]\n[start]\nx_m = 0.0\ny_m = 0.05\n[controller]\npreset = \"h2.toml\"\n[input]\nkeyframes = [{ t_s = 0.0, fx = 10.0, fy = 0.0 }]\n[sim]\nduration_s = 12.0\n[expect]\nreached_end = true\nfinal_abs_lateral_error_m_below = 0.001\n").unwrap();
    let o = cwa()
        .arg("sim")
        .arg(&scenario)
        .arg("--out")
        .arg(dir.join("o"))
        .arg("--check")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn tune_h2_for_a_chair_gives_the_chair_preset_and_sweeps() {
    let o = cwa().args(["tune", "h2", "--for-chair"]).output().unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && stdout.contains("P = 2.5000 /m², D = 3.7417 /m"),
        "{stdout}"
    );
    let dir = temp_dir("sweep");
    let o = cwa()
        .args(["tune", "h2", "--sweep", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && stdout.contains("0.00100") && stdout.contains("1000.0005"),
        "{stdout}"
    );
    assert!(dir.join("h2-sweep.png").exists());
    for bad in [
        vec!["--epsilon", "0"],
        vec!["--epsilon", "-1"],
        vec!["--epsilon", "nan"],
        vec!["--for-chair", "--l-ref", "1.0"],
    ] {
        let o = cwa().args(["tune", "h2"]).args(&bad).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && (err.contains("epsilon") || err.contains("l_ref")),
            "{bad:?}: {err}"
        );
    }
}

#[test]
fn plot_obstacle_force_draws_and_samples_the_curves() {
    let dir = temp_dir("force");
    let png = dir.join("f.png");
    let csv = dir.join("f.csv");
    let o = cwa()
        .args(["plot", "obstacle-force", "--r-s", "1.6", "--out"])
        .arg(&png)
        .arg("--csv")
        .arg(&csv)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        stdout.contains("a = ") && stdout.contains("F0 = ") && stdout.contains("Hmin = "),
        "{stdout}"
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("d_m,linear,hyperbola,hybrid"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() >= 1000);
    assert!(rows.last().unwrap()[0] > 1.6, "beyond r_s");
    assert!(rows
        .iter()
        .filter(|r| r[0] >= 1.6)
        .all(|r| r[1] == 0.0 && r[2] == 0.0 && r[3] == 0.0));
    assert_eq!(&std::fs::read(&png).unwrap()[..4], b"\x89PNG");
    let o = cwa()
        .args(["plot", "obstacle-force", "--hmax", "0.5", "--out"])
        .arg(dir.join("g.png"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("h_max_m"), "{err}");
}

#[test]
fn sim_with_obstacles_writes_world_columns_summary_and_sensor_csv() {
    let out = temp_dir("world");
    let o = cwa()
        .arg("sim")
        .arg(repo().join("examples/scenarios/07_wall_approach.toml"))
        .arg("--out")
        .arg(&out)
        .arg("--check")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for col in [
        "min_clearance_m",
        "collided",
        "f_ob_x",
        "f_ob_y",
        "f_fb_x",
        "f_fb_y",
    ] {
        assert!(header.split(',').any(|c| c == col), "trace lacks {col}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for key in ["min_clearance_m", "collided", "first_collision_t_s"] {
        assert!(summary.get(key).is_some(), "summary lacks {key}");
    }
    assert!(out.join("sensors.csv").exists());
}

/// The help lists every comparison and every preset, so that it
/// cannot drift from the code.
#[test]
fn help_lists_every_comparison_and_preset() {
    let compare = cwa().args(["compare", "--help"]).output().unwrap();
    let text = String::from_utf8_lossy(&compare.stdout);
    for name in cwa_compare::COMPARISONS {
        assert!(text.contains(name), "compare --help lacks {name}");
    }
    let sim = cwa().args(["sim", "--help"]).output().unwrap();
    let text = String::from_utf8_lossy(&sim.stdout);
    for name in cwa_control::PRESET_NAMES {
        assert!(text.contains(name), "sim --help lacks {name}");
    }
    let page = |name: &str| {
        std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../../docs")
                .join(name),
        )
        .unwrap()
    };
    let (comparisons, controller) = (page("COMPARISONS.md"), page("CONTROLLER.md"));
    for name in cwa_compare::COMPARISONS {
        assert!(
            comparisons.contains(name),
            "docs/COMPARISONS.md lacks {name}"
        );
    }
    for name in cwa_control::PRESET_NAMES {
        assert!(controller.contains(name), "docs/CONTROLLER.md lacks {name}");
    }
}

/// A scenario that asks for the mismatched pairing runs,
/// with a warning on stderr naming both keys.
#[test]
fn a_mismatched_bias_gets_a_warning_on_stderr() {
    let dir = temp_dir("mismatch");
    let f = dir.join("m.toml");
    std::fs::write(
        &f,
        "name = \"m\"\n[path]\ncontrol_points = [[0.0, 0.0], [4.0, 0.0], [8.0, 2.0]]\n[start]\nx_m = 0.0\ny_m = 0.0\n[controller]\ndesired_point = { bias = \"thesis\" }\n[sim]\nduration_s = 1.0\n",
    )
    .unwrap();
    let o = cwa()
        .args(["sim"])
        .arg(&f)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("warning")
            && err.contains("controller.desired_point.bias")
            && err.contains("controller.desired_point.source"),
        "{err}"
    );
}

/// `cwa tune h2 --for-chair --l-max nan` wrote a preset with
/// `beta = nan`; now it is refused and nothing is written.
#[test]
fn tune_refuses_non_finite_options() {
    let dir = temp_dir("tune-nan");
    let f = dir.join("p.toml");
    let o = cwa()
        .args(["tune", "h2", "--for-chair", "--l-max", "nan", "--write"])
        .arg(&f)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("l-max") || err.contains("beta"), "{err}");
    assert!(!f.exists());
}

/// A closed stdout (`cwa sim … | head -1`) ends the printing
/// quietly; the run still completes and writes its files.
#[test]
fn a_closed_pipe_is_no_panic() {
    let dir = temp_dir("pipe");
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../examples/scenarios/01_follow_from_offset.toml"
    );
    let o = std::process::Command::new("sh")
        .arg("-c")
        .arg(format!(
            "'{}' sim '{}' --out '{}' | head -c 1 > /dev/null",
            env!("CARGO_BIN_EXE_cwa"),
            scenario,
            dir.join("o").display()
        ))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert!(dir.join("o").join("summary.json").exists());
}

/// `cwa serve` on free loopback ports: it says where it listens,
/// `GET /state` has the state's fields (pose, command, error, safety,
/// loop), `/ws` streams at 30 Hz or more, a refused joystick exits non-zero
/// with the server's reason, and `--duration-s` ends it with exit 0.
#[test]
fn serve_state_ws_and_a_refused_joystick() {
    let dir = temp_dir("serve-js");
    let served = support::serve_for(&dir, 6.0);
    let (link, http, token) = (&served.link, &served.http, &served.token);
    // GET /state, with the token.
    let v = support::state(http, token);
    for key in [
        "t_s",
        "cycle",
        "mode",
        "pose",
        "v_mps",
        "omega_radps",
        "wheels",
        "s_d_m",
        "lateral_error_m",
        "lambda",
        "stick",
        "feedback",
        "safety",
        "danger",
        "client",
        "loop",
    ] {
        assert!(v.get(key).is_some(), "/state lacks {key}: {v}");
    }
    assert!(
        ["no-client", "ok", "stale", "inhibited"].contains(&v["safety"].as_str().unwrap()),
        "{v}"
    );
    assert!(v["loop"]["rate_hz"].as_f64() == Some(100.0));
    // /ws: count messages over one second.
    let mut ws = support::websocket(http, token, "/ws");
    let t0 = std::time::Instant::now();
    let mut n = 0;
    while t0.elapsed().as_secs_f64() < 1.0 {
        let m = ws.read().unwrap();
        if let tungstenite::Message::Text(t) = m {
            let v: serde_json::Value = serde_json::from_str(t.as_str()).unwrap();
            assert!(v.get("cycle").is_some());
            n += 1;
        }
    }
    assert!(n >= 30, "{n} messages in 1 s");
    // A second driver is refused, with the reason, and exits non-zero.
    let script = dir.join("s.toml");
    std::fs::write(&script, "rate_hz = 50\nduration_s = 3\nkeyframes = [{ t_s = 0, fx = 0, fy = 0 }]\nat_end = \"disconnect\"\n").unwrap();
    let first = cwa()
        .args(["joystick", "--connect", link, "--input"])
        .arg(format!("script:{}", script.display()))
        .env("CWA_TOKEN", token)
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(500));
    let second = cwa()
        .args(["joystick", "--connect", link, "--input"])
        .arg(format!("script:{}", script.display()))
        .env("CWA_TOKEN", token)
        .output()
        .unwrap();
    assert!(!second.status.success());
    let err = String::from_utf8_lossy(&second.stderr);
    assert!(
        err.contains("refused") && err.contains("another client drives"),
        "{err}"
    );
    let first = first.wait_with_output().unwrap();
    assert!(first.status.success());
    let status = served.proc.finish();
    assert!(status.success(), "--duration-s ends with exit 0");
}

/// A served session is recorded, and `cwa replay` runs its inputs
/// through the same cycle bit for bit; a changed command is found with its
/// cycle, a truncated file is refused with an error, never a panic.
#[test]
fn a_recorded_session_replays_bit_for_bit() {
    let dir = temp_dir("record");
    let served = support::serve_for(&dir, 3.0);
    let rec = dir.join("rec");
    let link = served.link.clone();
    let script = dir.join("s.toml");
    std::fs::write(&script, "rate_hz = 50\nduration_s = 2\nkeyframes = [{ t_s = 0, fx = 0, fy = 0 }, { t_s = 0.3, fx = 8, fy = 4 }]\nat_end = \"disconnect\"\n").unwrap();
    let js = cwa()
        .args(["joystick", "--connect", &link, "--input"])
        .arg(format!("script:{}", script.display()))
        .env("CWA_TOKEN", &served.token)
        .output()
        .unwrap();
    assert!(
        js.status.success(),
        "{}",
        String::from_utf8_lossy(&js.stderr)
    );
    assert!(served.proc.finish().success());
    let file = rec.join("session.mcap");
    let o = cwa().arg("replay").arg(&file).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && text.contains("bit-identical ("),
        "{text}"
    );
    // --out: the session's cwa sim outputs, one trace row a cycle.
    let cycles: usize = text
        .trim()
        .strip_prefix("bit-identical (")
        .and_then(|t| t.split(' ').next())
        .unwrap()
        .parse()
        .unwrap();
    let outd = dir.join("replayed");
    let o = cwa()
        .arg("replay")
        .arg(&file)
        .arg("--out")
        .arg(&outd)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let trace = std::fs::read_to_string(outd.join("trace.csv")).unwrap();
    assert_eq!(trace.lines().count(), cycles + 1);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(outd.join("summary.json")).unwrap()).unwrap();
    assert!(summary["distance_m"].as_f64().unwrap() > 0.1, "{summary}");
    assert!(
        std::fs::metadata(outd.join("trajectory.png"))
            .unwrap()
            .len()
            > 1000
    );
    // Walk-through programming works on the recording too.
    let o = cwa()
        .args(["path", "from-trace"])
        .arg(&file)
        .args(["--every-m", "0.3", "--out"])
        .arg(dir.join("from-session.toml"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(dir.join("from-session.toml").is_file());
    // The sonar ring's 24 ranges are a channel of their own.
    let raw = std::fs::read(&file).unwrap();
    let sonar = String::from_utf8_lossy(&raw);
    let at = sonar
        .find("{\"cycle\":100,\"ranges_m\":[")
        .expect("a /sonar message");
    let list = &sonar[at..];
    let list = &list[list.find('[').unwrap() + 1..list.find(']').unwrap()];
    assert_eq!(list.split(',').count(), 24, "{list}");
    // A command changed in the file: found, with its cycle.
    let mut bytes = std::fs::read(&file).unwrap();
    let needle = b"\"v_mps\":0.";
    let at = bytes
        .windows(needle.len())
        .enumerate()
        .filter(|(_, w)| *w == needle)
        .map(|(i, _)| i)
        .nth(60)
        .expect("a moving cycle");
    let d = at + needle.len();
    bytes[d] = if bytes[d] == b'9' { b'8' } else { b'9' };
    let tampered = dir.join("tampered.mcap");
    std::fs::write(&tampered, &bytes).unwrap();
    let o = cwa().arg("replay").arg(&tampered).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text.contains("differs") && text.contains("recorded v ="),
        "{text}"
    );
    // Truncated: an error that names the file, no panic.
    let truncated = dir.join("truncated.mcap");
    std::fs::write(&truncated, &std::fs::read(&file).unwrap()[..5000]).unwrap();
    let o = cwa().arg("replay").arg(&truncated).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("truncated.mcap") && !err.contains("panicked"),
        "{err}"
    );
}

/// The joystick's device back ends fail before connecting, with
/// a message that names what is missing: the evdev device's path, or the
/// terminal the keyboard needs (tests run without one).
#[test]
fn a_missing_joystick_or_terminal_is_named() {
    let o = cwa()
        .args([
            "joystick",
            "--connect",
            "127.0.0.1:9",
            "--input",
            "evdev:/dev/input/event-cwa-missing",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("/dev/input/event-cwa-missing"),
        "{err}"
    );
    let o = cwa()
        .args([
            "joystick",
            "--connect",
            "127.0.0.1:9",
            "--input",
            "keyboard",
        ])
        .stdin(std::process::Stdio::null())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("not a TTY"), "{err}");
    let o = cwa()
        .args(["joystick", "--input", "mouse"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("--input mouse"),
        "{err}"
    );
}

/// `cwa bench` runs both benchmarks to the end and prints each
/// figure beside its floor (the figures themselves are for the README, not
/// checked here: these machines are noisy).
#[test]
fn bench_prints_each_figure_beside_its_floor() {
    let o = cwa()
        .args(["bench", "all", "--seconds", "1", "--frames", "200"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for row in [
        "| 100 Hz | bare |",
        "| 100 Hz | live |",
        "| 1000 Hz | bare |",
        "| 1000 Hz | live |",
        "| bare TCP echo (round trip) |",
        "| link: stick frame → feedback reply |",
        "Nagle stalls",
    ] {
        assert!(text.contains(row), "{row} missing in:\n{text}");
    }
    assert_eq!(
        text.matches("| 1000 Hz | live |").count(),
        2,
        "idle and loaded"
    );
    let o = cwa().args(["bench", "sideways"]).output().unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr)
        .contains("expected loop, latency, all, experiment or flood"));
}

/// `cwa path from-trace` makes a path file of a driven trail,
/// from a `cwa sim` trace (thinned or fitted), that `cwa sim` accepts; the
/// path follows the trail (checked against the trace's own points); a bad
/// row is named by its line.
#[test]
fn path_from_trace_makes_a_path_cwa_sim_accepts() {
    let dir = temp_dir("from-trace");
    let o = cwa()
        .arg("sim")
        .arg(repo().join("examples/scenarios/03_obstacle_deviation.toml"))
        .arg("--out")
        .arg(dir.join("run"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let trace = dir.join("run/trace.csv");
    for (args, name) in [
        (vec!["--every-m", "1.0"], "thinned.toml"),
        (vec!["--fit", "12", "--smooth", "0.1"], "fitted.json"),
    ] {
        let out = dir.join(name);
        let o = cwa()
            .args(["path", "from-trace"])
            .arg(&trace)
            .args(&args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(String::from_utf8_lossy(&o.stdout).contains("control points from"));
        let sc = dir.join(format!("{name}.scenario.toml"));
        std::fs::write(
            &sc,
            format!(
                "name = \"taught\"\n[path]\nfile = \"{}\"\n[start]\nx_m = 0.0\ny_m = 0.0\nheading_deg = 0.0\n[controller]\npreset = \"chair\"\nmode = \"elastic\"\n[input]\nkeyframes = [{{ t_s = 0.0, fx = 5.0, fy = 0.0 }}]\n[sim]\ndt_s = 0.01\nduration_s = 3.0\n",
                out.display()
            ),
        )
        .unwrap();
        let o = cwa()
            .arg("sim")
            .arg(&sc)
            .arg("--out")
            .arg(dir.join("rerun"))
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    // The thinned path's control points are trace points, in order, about
    // a metre apart (read back from the file, compared with the trace).
    let text = std::fs::read_to_string(dir.join("thinned.toml")).unwrap();
    let file: toml::Value = toml::from_str(&text).unwrap();
    let cps: Vec<(f64, f64)> = file["control_points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p[0].as_float().unwrap(), p[1].as_float().unwrap()))
        .collect();
    let rows: Vec<(f64, f64)> = std::fs::read_to_string(&trace)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[1].parse().unwrap(), f[2].parse().unwrap())
        })
        .collect();
    for w in cps.windows(2).take(cps.len().saturating_sub(2)) {
        let d = ((w[1].0 - w[0].0).powi(2) + (w[1].1 - w[0].1).powi(2)).sqrt();
        assert!((0.99..1.2).contains(&d), "spacing {d}");
    }
    for p in &cps {
        assert!(rows.iter().any(|r| r == p), "{p:?} is a trace point");
    }
    // A damaged row is named by its line.
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "t_s,x_m,y_m\n0,0,0\n0.1,zero,0\n").unwrap();
    let o = cwa()
        .args(["path", "from-trace"])
        .arg(&bad)
        .arg("--out")
        .arg(dir.join("x.toml"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("bad.csv:3") && err.contains("x_m"),
        "{err}"
    );
    assert!(!dir.join("x.toml").exists());
}

/// `cwa stats ttest2`, MATLAB's ttest2, on raw
/// samples from a list and from a file, and on summaries; the p-values are
/// SciPy 1.17.1's (`scipy.stats.ttest_ind`, `ttest_ind_from_stats`).
#[test]
fn stats_ttest2_prints_t_df_p_and_h() {
    let dir = temp_dir("ttest2");
    let file = dir.join("b.txt");
    std::fs::write(&file, "2\n4\n6\n\n8\n10\n12\n14\n").unwrap();
    let o = cwa()
        .args(["stats", "ttest2", "--a", "1,2,3,4,5", "--b"])
        .arg(&file)
        .args(["--vartype", "unequal", "--tail", "left", "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(
        (v["t"].as_f64().unwrap() + 2.809757434745082).abs() < 1e-12,
        "{v}"
    );
    assert!(
        (v["df"].as_f64().unwrap() - 8.037105751391467).abs() < 1e-9,
        "{v}"
    );
    assert!(
        (v["p"].as_f64().unwrap() - 0.01137362763983546).abs() < 1e-9,
        "{v}"
    );
    assert_eq!(v["h"], 1);
    let o = cwa()
        .args([
            "stats",
            "ttest2",
            "--summary-a",
            "5.2,1.1,12",
            "--summary-b",
            "4.4,1.6,15",
        ])
        .args(["--vartype", "unequal"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && text.contains("p = 0.13749808405") && text.contains("h = 0"),
        "{text}"
    );
    let bad = dir.join("bad.txt");
    std::fs::write(&bad, "1\n2\nthree\n").unwrap();
    let o = cwa()
        .args(["stats", "ttest2", "--a"])
        .arg(&bad)
        .args(["--b", "1,2,3"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("bad.txt:3"), "{err}");
}

/// The pooled two-sample t statistic and its degrees of freedom, by hand:
/// `t = (x̄ − ȳ) / (s_p √(1/n + 1/m))`, `s_p² = ((n−1)s_x² + (m−1)s_y²)/(n+m−2)`.
fn pooled_t(a: &[f64], b: &[f64]) -> (f64, f64) {
    let mean = |x: &[f64]| x.iter().sum::<f64>() / x.len() as f64;
    let ss = |x: &[f64]| x.iter().map(|v| (v - mean(x)).powi(2)).sum::<f64>();
    let (n, m) = (a.len() as f64, b.len() as f64);
    let sp2 = (ss(a) + ss(b)) / (n + m - 2.0);
    (
        (mean(a) - mean(b)) / (sp2 * (1.0 / n + 1.0 / m)).sqrt(),
        n + m - 2.0,
    )
}

/// A sample list that begins with a negative number is a value, not a flag,
/// in every form (`--a -1.2,3.4`, `--a=-1.2,3.4`, `--summary-a -2.5,…`).
/// With two values a side the pooled test has 2 degrees of freedom, where
/// Student's t has a closed form: `P(|T| > t) = 1 − t/√(t² + 2)`, and the
/// left tail `P(T < t) = ½ + t/(2√(t² + 2))`.
#[test]
fn negative_samples_are_taken_as_written() {
    let (a, b) = ([-1.2, 3.4], [0.5, 2.0]);
    let (t, df) = pooled_t(&a, &b);
    assert_eq!(df, 2.0);
    let both = 1.0 - t.abs() / (t * t + 2.0).sqrt();
    let left = 0.5 + t / (2.0 * (t * t + 2.0).sqrt());
    let json = |args: &[&str]| -> serde_json::Value {
        let o = cwa()
            .args(["stats", "ttest2"])
            .args(args)
            .arg("--json")
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        serde_json::from_slice(&o.stdout).unwrap()
    };
    for args in [
        &["--a", "-1.2,3.4", "--b", "0.5,2"][..],
        &["--a=-1.2,3.4", "--b=0.5,2"],
        &["--b", "0.5,2", "--a", "-1.2,3.4"],
    ] {
        let v = json(args);
        assert!(
            (v["t"].as_f64().unwrap() - t).abs() < 1e-12,
            "{args:?}: {v}"
        );
        assert!(
            (v["p"].as_f64().unwrap() - both).abs() < 1e-9,
            "{args:?}: {v}"
        );
    }
    let v = json(&["--a", "-1.2,3.4", "--b", "0.5,2", "--tail", "left"]);
    assert!((v["p"].as_f64().unwrap() - left).abs() < 1e-9, "{v}");
    // Both samples negative, and a summary with a negative mean: a = (−3, −2),
    // b = (−1.5, 0.5) have means −2.5 and −0.5, SDs √0.5 and √2.
    let (t2, _) = pooled_t(&[-3.0, -2.0], &[-1.5, 0.5]);
    let p2 = 1.0 - t2.abs() / (t2 * t2 + 2.0).sqrt();
    for args in [
        &["--a", "-3,-2", "--b", "-1.5,0.5"][..],
        &[
            "--summary-a",
            "-2.5,0.7071067811865476,2",
            "--summary-b",
            "-0.5,1.4142135623730951,2",
        ],
    ] {
        let v = json(args);
        assert!(
            (v["t"].as_f64().unwrap() - t2).abs() < 1e-9,
            "{args:?}: {v}"
        );
        assert!(
            (v["p"].as_f64().unwrap() - p2).abs() < 1e-9,
            "{args:?}: {v}"
        );
    }
    // A negative alpha reaches the test's own check, which names it.
    let o = cwa()
        .args([
            "stats", "ttest2", "--a", "-1,2", "--b", "0,1", "--alpha", "-0.05",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("alpha") && err.contains("-0.05"),
        "{err}"
    );
}

#[test]
fn experiment_run_analyze_and_sweep() {
    let dir = temp_dir("experiment");
    let protocol = repo().join("examples/protocols/case2-obstacle.toml");
    let run = |out: &Path, jobs: &str| {
        let o = cwa()
            .args(["experiment", "run"])
            .arg(&protocol)
            .args(["--subjects", "1", "--seed", "9", "--jobs", jobs, "--out"])
            .arg(out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let text = run(&dir.join("a"), "1");
    assert!(
        text.contains("case2-obstacle: 20 trials of 1 subjects"),
        "{text}"
    );
    run(&dir.join("b"), "2");
    for f in [
        "trials.csv",
        "manifest.json",
        "scene.json",
        "traces.parquet",
    ] {
        assert_eq!(
            std::fs::read(dir.join("a").join(f)).unwrap(),
            std::fs::read(dir.join("b").join(f)).unwrap(),
            "{f} differs with --jobs"
        );
    }
    let trials = std::fs::read_to_string(dir.join("a/trials.csv")).unwrap();
    assert!(trials.starts_with("protocol,condition,subject,trial,seed,travel_time_s,parallel_move,normal_move,min_distance_m,collided,contact,target_unreached,oscillations,danger_time_s,outcome,cycles\n"));
    assert_eq!(trials.lines().count(), 21);
    let o = cwa()
        .args(["experiment", "analyze"])
        .arg(dir.join("a"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success() && text.contains("report.md"), "{text}");
    for f in [
        "stats.csv",
        "ttests.csv",
        "report.md",
        "trajectories-Ty1.png",
        "normplot-min_distance_m.png",
        "joystick-move.png",
    ] {
        assert!(dir.join("a").join(f).is_file(), "{f}");
    }
    let o = cwa()
        .args(["experiment", "sweep"])
        .arg(&protocol)
        .args([
            "--param",
            "beta",
            "--values",
            "0,0.25",
            "--subjects",
            "1",
            "--out",
        ])
        .arg(dir.join("sweep"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success() && text.contains("| 0 | Ty1 |"), "{text}");
    let csv = std::fs::read_to_string(dir.join("sweep/sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2 * 4);
    assert!(dir.join("sweep/sweep.png").is_file());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn experiment_analyze_against_thesis_writes_the_findings_table() {
    let dir = temp_dir("against-thesis");
    let o = cwa()
        .args(["experiment", "run"])
        .arg(repo().join("examples/protocols/case1-wall.toml"))
        .args(["--subjects", "2", "--no-traces", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = cwa()
        .args(["experiment", "analyze"])
        .arg(&dir)
        .arg("--against-thesis")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && text.contains("findings hold)"),
        "{text}"
    );
    let md = std::fs::read_to_string(dir.join("thesis.md")).unwrap();
    assert!(
        md.contains("| verdict |") && md.contains("| case1-sd-ty2-ty1 |"),
        "{md}"
    );
    let rows = md.lines().filter(|l| l.starts_with("| case1-")).count();
    let judged = md
        .lines()
        .filter(|l| l.ends_with("| **holds** |") || l.ends_with("| **does not hold** |"))
        .count();
    assert!(rows == 6 && judged == rows, "{md}");
    assert!(md.contains(" of 6 findings hold."), "{md}");
    let csv = std::fs::read_to_string(dir.join("thesis.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 6, "{csv}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn experiment_errors_name_what_and_where() {
    let dir = temp_dir("experiment-errors");
    let protocol = repo().join("examples/protocols/case1-wall.toml");
    let fails = |args: &[&str], needle: &str| {
        let o = cwa().args(args).output().unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && e.contains(needle), "{args:?}: {e}");
    };
    let p = protocol.display().to_string();
    let out = dir.display().to_string();
    fails(
        &["experiment", "run", &p, "--subjects", "0", "--out", &out],
        "--subjects",
    );
    fails(
        &["experiment", "run", "no-such.toml", "--out", &out],
        "no-such.toml",
    );
    fails(
        &["experiment", "run", &p, "--jobs", "0", "--out", &out],
        "--jobs",
    );
    fails(
        &[
            "experiment",
            "sweep",
            &p,
            "--param",
            "gamma",
            "--values",
            "1",
        ],
        "gamma",
    );
    fails(&["experiment", "analyze", &out], "trials.csv");
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        std::fs::read_to_string(&protocol)
            .unwrap()
            .replace(
                "../scenarios/",
                &format!("{}/examples/scenarios/", repo().display()),
            )
            .replace("obstacle = \"wall\"", "obstacle = \"sofa\""),
    )
    .unwrap();
    fails(
        &[
            "experiment",
            "run",
            &bad.display().to_string(),
            "--out",
            &out,
        ],
        "measure.obstacle",
    );
    let o = cwa().args(["experiment", "--help"]).output().unwrap();
    let help = String::from_utf8_lossy(&o.stdout);
    for needle in [
        "lab-task.toml",
        "[[conditions]]",
        "not a claim about people",
        "trials.csv",
    ] {
        assert!(help.contains(needle), "help lacks {needle}");
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn bench_experiment_prints_its_rounds() {
    let o = cwa()
        .args(["bench", "experiment", "--trials", "20"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        text.contains("| every trial 60 s | 1 | 20 | 120000 |"),
        "{text}"
    );
    assert!(
        text.contains("as written (end rules)") && text.contains("speed-up on"),
        "{text}"
    );
}

#[test]
fn experiment_serve_files_a_persons_trials() {
    use std::io::{BufRead, BufReader};
    let dir = temp_dir("experiment-serve");
    let protocol = case1_one_trial_each(&dir);
    let (link, http) = (
        format!("127.0.0.1:{}", free_port()),
        format!("127.0.0.1:{}", free_port()),
    );
    let out = dir.join("study");
    let mut serve = cwa()
        .args(["experiment", "serve"])
        .arg(&protocol)
        .args([
            "--subject",
            "4",
            "--trials",
            "2",
            "--pause-s",
            "0.2",
            "--link",
            &link,
            "--http",
            &http,
            "--out",
        ])
        .arg(&out)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(serve.stdout.take().unwrap()).lines();
    let mut said = Vec::new();
    let mut token = None;
    for l in lines.by_ref() {
        let l = l.unwrap();
        token = l.split_once("/?token=").map(|(_, t)| t.to_string());
        said.push(l);
        if token.is_some() {
            break;
        }
    }
    let token = token.expect("the open line with the token");
    assert!(
        said.iter().any(|l| l.contains("close your eyes")),
        "{said:?}"
    );
    // The person: forward from 0.5 s, let go at 9.5 s (the chair stops
    // short of the wall, across the line), again for the second trial.
    let script = dir.join("stick.toml");
    std::fs::write(&script, "rate_hz = 50\nduration_s = 40\nat_end = \"neutral\"\nkeyframes = [{ t_s = 0, fx = 0, fy = 0 }, { t_s = 0.5, fx = 8, fy = 0 }, { t_s = 9.5, fx = 0, fy = 0 }]\n").unwrap();
    let mut js = cwa()
        .args(["joystick", "--reconnect", "--connect", &link, "--input"])
        .arg(format!("script:{}", script.display()))
        .env("CWA_TOKEN", &token)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    for l in lines {
        said.push(l.unwrap());
    }
    let status = serve.wait().unwrap();
    let _ = std::process::Command::new("kill")
        .args(["-INT", &js.id().to_string()])
        .status();
    let _ = js.wait();
    assert!(status.success(), "{said:#?}");
    assert!(
        said.iter().any(|l| l.starts_with("all 2 trials filed")),
        "{said:#?}"
    );
    subject_4s_two_trials_are_filed(&out);
    let _ = std::fs::remove_dir_all(dir);
}

/// Case 1 (the wall) with one trial a condition, its scenarios named from
/// the repository, written to `dir/p.toml`.
fn case1_one_trial_each(dir: &Path) -> PathBuf {
    let protocol = dir.join("p.toml");
    std::fs::write(
        &protocol,
        std::fs::read_to_string(repo().join("examples/protocols/case1-wall.toml"))
            .unwrap()
            .replace(
                "../scenarios/",
                &format!("{}/examples/scenarios/", repo().display()),
            )
            .replace("trials_per_condition = 5", "trials_per_condition = 1"),
    )
    .unwrap();
    protocol
}

/// A port free on loopback a moment ago.
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// Subject 4's two trials of Case 1 filed under `out`, both successes:
/// their rows, traces and recording, the manifest and the scene, which
/// `cwa experiment analyze` reads.
fn subject_4s_two_trials_are_filed(out: &Path) {
    let trials = std::fs::read_to_string(out.join("trials.csv")).unwrap();
    let rows: Vec<&str> = trials.lines().skip(1).collect();
    assert_eq!(rows.len(), 2, "{trials}");
    assert!(
        rows[0].starts_with("case1-wall,Ty1,4,1,0,")
            && rows[1].starts_with("case1-wall,Ty2,4,1,0,"),
        "{trials}"
    );
    assert!(rows.iter().all(|r| r.contains(",success,")), "{trials}");
    for f in [
        "trials/s004-Ty1-t01.csv",
        "trials/s004-Ty2-t01.csv",
        "sessions/s004-Ty1-t01/session.mcap",
        "manifest.json",
        "scene.json",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let o = cwa()
        .args(["experiment", "analyze"])
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[cfg(feature = "ros2")]
#[test]
fn ros2_settings_are_checked_before_any_dds_starts() {
    // Every case fails validation before a participant exists, so no DDS
    // traffic is sent (these run outside a network namespace).
    let fails = |args: &[&str], needle: &str| {
        let o = cwa().args(args).output().unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && e.contains(needle), "{args:?}: {e}");
        assert!(!e.contains("node /"), "{args:?}: a node was started: {e}");
    };
    fails(&["ros2", "--set", "ros2.qos.depth=0"], "ros2.qos.depth");
    fails(
        &["ros2", "--set", "ros2.topics.cmd_vel=\"bad name\""],
        "ros2.topics.cmd_vel",
    );
    fails(
        &["ros2", "--set", "ros2.joy.axis_forward=0"],
        "ros2.joy.axis_forward",
    );
    fails(&["ros2", "--set", "ros2.nonsense=1"], "nonsense");
    fails(&["ros2", "--set", "novalue"], "expected KEY=VALUE");
    fails(
        &["ros2", "--set", "controller.gains.p=-1"],
        "controller.gains.p",
    );
    fails(&["ros2-sim", "--publish-path", "x=1,2"], "--publish-path");
    fails(&["ros2-sim", "--duration-s=-1"], "--duration-s");
    let o = cwa().args(["ros2", "--help"]).output().unwrap();
    let help = String::from_utf8_lossy(&o.stdout);
    for needle in [
        "geometry_msgs/Twist",
        "nav_msgs/Odometry",
        "sensor_msgs/Joy",
        "deadman",
        "ros2.loopback_only",
    ] {
        assert!(help.contains(needle), "ros2 --help lacks {needle}");
    }
}

/// The main job's build has no DDS stack: `cwa ros2` and `cwa ros2-sim`
/// say how to get it, and nothing starts.
#[cfg(not(feature = "ros2"))]
#[test]
fn without_ros2_the_ros2_commands_say_how_to_build_them() {
    for cmd in ["ros2", "ros2-sim"] {
        let o = cwa()
            .args([cmd, "--set", "ros2.qos.depth=0"])
            .output()
            .unwrap();
        assert!(!o.status.success(), "{cmd}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("--features ros2"), "{cmd}: {err}");
    }
}

#[test]
fn a_session_with_a_gui_reset_replays_bit_for_bit() {
    // The loop records the restarts it applies, so the replay restarts at
    // the same cycle (before, a reset made the replay differ).
    let dir = temp_dir("reset-replay");
    let support::Served {
        proc: server,
        http,
        token,
        ..
    } = support::serve_for(&dir, 3.0);
    std::thread::sleep(std::time::Duration::from_millis(500));
    let body = r#"{"x_m": 1.0, "y_m": 0.5, "heading_rad": 0.25}"#;
    let reply = support::authed(&http, &token, "POST", "/api/reset", Some(body));
    assert_eq!(reply.status, 200, "{reply:?}");
    assert!(server.finish().success());
    let trace = support::replayed_trace(&dir.join("rec/session.mcap"), &dir.join("replayed"));
    // The replayed chair stands at the reset pose at the end.
    let last: Vec<&str> = trace.lines().last().unwrap().split(',').collect();
    assert_eq!(
        (last[1], last[2], last[3]),
        ("1", "0.5", "0.25"),
        "{:?}",
        &last[..4]
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// Two changes of different parameters sent at once by two clients (β by
/// `/api/beta`, the Auto mode's speed by `/api/params`), 20 times each
/// with new values: the state ends with both last values, never one lost
/// to the other (each is a patch the loop resolves on the set in effect).
/// A body with neither field, or an unknown one, is refused naming it.
#[test]
fn two_changes_of_different_fields_at_once_both_take_effect() {
    let dir = temp_dir("patches");
    let served = support::serve_for(&dir, 20.0);
    let (http, token) = (served.http.clone(), served.token.clone());
    for round in 0..20u32 {
        let beta = 0.2 + 0.01 * f64::from(round);
        let speed = 0.3 + 0.01 * f64::from(round);
        let (h1, t1) = (http.clone(), token.clone());
        let a = std::thread::spawn(move || {
            support::authed(
                &h1,
                &t1,
                "POST",
                "/api/beta",
                Some(&format!("{{\"beta\": {beta}}}")),
            )
        });
        let (h2, t2) = (http.clone(), token.clone());
        let b = std::thread::spawn(move || {
            support::authed(
                &h2,
                &t2,
                "POST",
                "/api/params",
                Some(&format!("{{\"auto_speed_mps\": {speed}}}")),
            )
        });
        let (ra, rb) = (a.join().unwrap(), b.join().unwrap());
        assert_eq!((ra.status, rb.status), (200, 200), "{ra:?} {rb:?}");
        // Both answered: the loop applied both; the next state has both.
        let t0 = std::time::Instant::now();
        let st = loop {
            let st = support::state(&http, &token);
            let both = st["params"]["beta"].as_f64() == Some(beta)
                && st["params"]["auto_speed_mps"].as_f64() == Some(speed);
            if both || t0.elapsed().as_secs() >= 1 {
                break st;
            }
        };
        assert_eq!(
            (
                st["params"]["beta"].as_f64(),
                st["params"]["auto_speed_mps"].as_f64()
            ),
            (Some(beta), Some(speed)),
            "round {round}: {}",
            st["params"]
        );
    }
    for (body, word) in [("{}", "at least one"), (r#"{"gamma": 1}"#, "gamma")] {
        let r = support::authed(&http, &token, "POST", "/api/params", Some(body));
        assert!(r.status == 422 || r.status == 400, "{body}: {r:?}");
        assert!(r.body.contains(word), "{body}: {}", r.body);
    }
}

#[test]
fn a_beta_the_loop_refuses_reaches_the_gui_with_its_reason_and_the_state_shows_the_one_in_effect() {
    let dir = temp_dir("beta-answer");
    let support::Served {
        proc: server,
        http,
        token,
        ..
    } = support::serve_for(&dir, 6.0);
    let before = support::state(&http, &token);
    let beta0 = before["params"]["beta"].as_f64().unwrap();
    let refused = support::authed(
        &http,
        &token,
        "POST",
        "/api/beta",
        Some(r#"{"beta": -1.0}"#),
    );
    assert_eq!(refused.status, 422, "{refused:?}");
    assert!(refused.body.contains("beta"), "{}", refused.body);
    assert_eq!(
        support::state(&http, &token)["params"]["beta"].as_f64(),
        Some(beta0)
    );
    let taken = support::authed(
        &http,
        &token,
        "POST",
        "/api/beta",
        Some(r#"{"beta": 0.25}"#),
    );
    assert_eq!(taken.status, 200, "{taken:?}");
    let l_max = taken.json()["l_max_m"].as_f64().unwrap();
    // The loop answered before its cycle's state went out: the next state
    // has it.
    let t0 = std::time::Instant::now();
    let st = loop {
        let st = support::state(&http, &token);
        if st["params"]["beta"].as_f64() == Some(0.25) || t0.elapsed().as_secs() >= 1 {
            break st;
        }
    };
    assert_eq!(st["params"]["beta"].as_f64(), Some(0.25));
    // l_max = β F_ymax / P, from the loop's parameters.
    let fy_max = st["params"]["fy_max"].as_f64().unwrap();
    assert!((st["params"]["l_max_m"].as_f64().unwrap() - l_max).abs() < 1e-12);
    assert!(l_max > 0.0 && (l_max / (0.25 * fy_max)).is_finite());
    // The scene holds no copy of the parameters.
    let scene = support::authed(&http, &token, "GET", "/scene", None).json();
    assert!(scene.get("beta").is_none(), "{scene}");
    server.finish();
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn experiment_fit_identifies_a_run_and_run_takes_the_population() {
    let dir = temp_dir("fit");
    let small = case2_ty4_one_subject(&dir);
    let (run, pop) = (dir.join("run"), dir.join("population.toml"));
    // The default traces are thinned (10 Hz): the fit refuses them, naming
    // the trial and saying what it needs.
    let thin = dir.join("thin");
    cwa_ok(&[
        "experiment".as_ref(),
        "run".as_ref(),
        small.as_ref(),
        "--seed".as_ref(),
        "3".as_ref(),
        "--out".as_ref(),
        thin.as_ref(),
    ]);
    let o = cwa()
        .args(["experiment", "fit"])
        .arg(&thin)
        .arg("--protocol")
        .arg(&small)
        .arg("--out")
        .arg(dir.join("no.toml"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("Ty4 trial 1") && e.contains("--trace-every 1"),
        "{e}"
    );
    assert!(!dir.join("no.toml").exists());
    cwa_ok(&[
        "experiment".as_ref(),
        "run".as_ref(),
        small.as_ref(),
        "--seed".as_ref(),
        "3".as_ref(),
        "--trace-every".as_ref(),
        "1".as_ref(),
        "--out".as_ref(),
        run.as_ref(),
    ]);
    let said = cwa_ok(&[
        "experiment".as_ref(),
        "fit".as_ref(),
        run.as_ref(),
        "--protocol".as_ref(),
        small.as_ref(),
        "--out".as_ref(),
        pop.as_ref(),
    ]);
    assert!(said.contains("1 subjects fitted"), "{said}");
    let fitted = std::fs::read_to_string(&pop).unwrap();
    assert!(
        fitted.contains("[[subject]]") && fitted.contains("reaction_time_s"),
        "{fitted}"
    );
    // The fitted subject's parameters are near the drawn ones (manifest).
    let manifest = std::fs::read_to_string(run.join("manifest.json")).unwrap();
    let m: serde_json::Value = serde_json::from_str(&manifest).unwrap();
    let drawn = m["driver_parameters"][0]["preferred_speed"]
        .as_f64()
        .unwrap();
    let f: toml::Table = toml::from_str(&fitted).unwrap();
    let est = f["subject"][0]["params"]["preferred_speed"]
        .as_float()
        .unwrap();
    assert!((est - drawn).abs() < 0.1, "{est} vs {drawn}");
    // Run the fitted population: its manifest carries the fitted values.
    let again = dir.join("again");
    cwa_ok(&[
        "experiment".as_ref(),
        "run".as_ref(),
        small.as_ref(),
        "--population".as_ref(),
        pop.as_ref(),
        "--no-traces".as_ref(),
        "--out".as_ref(),
        again.as_ref(),
    ]);
    let m2: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(again.join("manifest.json")).unwrap())
            .unwrap();
    assert_eq!(
        m2["driver_parameters"][0]["preferred_speed"].as_f64(),
        Some(est)
    );
    a_bad_population_file_is_refused_by_name(&dir, &small);
}

/// One subject, one trial of Case 2 in Ty4 (vision and force feedback,
/// its last condition): a small study to fit, written to
/// `dir/small.toml`.
fn case2_ty4_one_subject(dir: &Path) -> PathBuf {
    let case2 = repo().join("examples/protocols/case2-obstacle.toml");
    let text = std::fs::read_to_string(&case2).unwrap();
    let scenario = repo().join("examples/scenarios/08_obstacle_before_doorway.toml");
    let text = text
        .replace(
            "\"../scenarios/08_obstacle_before_doorway.toml\"",
            &format!("{:?}", scenario.display().to_string()),
        )
        .replace("trials_per_condition = 5", "trials_per_condition = 1")
        .replace("subjects = 6 ", "subjects = 1 ");
    // Only its last condition (Ty4, vision and force feedback).
    let parts: Vec<&str> = text.split("[[conditions]]").collect();
    let text = format!("{}[[conditions]]{}", parts[0], parts[parts.len() - 1]);
    let small = dir.join("small.toml");
    std::fs::write(&small, text).unwrap();
    small
}

/// Runs `cwa` with `args`, which must succeed; its standard output.
fn cwa_ok(args: &[&std::ffi::OsStr]) -> String {
    let o = cwa().args(args).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A population file without subjects is refused by `experiment run` of
/// the protocol `small`, naming the file.
fn a_bad_population_file_is_refused_by_name(dir: &Path, small: &Path) {
    std::fs::write(
        dir.join("bad.toml"),
        "protocol = \"x\"\nmethod = \"y\"\nsubject = []\n",
    )
    .unwrap();
    let o = cwa()
        .args(["experiment", "run"])
        .arg(small)
        .arg("--population")
        .arg(dir.join("bad.toml"))
        .args(["--no-traces", "--out"])
        .arg(dir.join("bad"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("bad.toml") && e.contains("no [[subject]]"),
        "{e}"
    );
}

#[test]
fn path_plan_writes_a_path_through_the_ward_door_and_a_refusal_writes_nothing() {
    let dir = temp_dir("path-plan");
    let map = repo().join("examples/maps/ward.yaml");
    let out = dir.join("ward.toml");
    let o = cwa()
        .args(["path", "plan", "--map"])
        .arg(&map)
        .args(["--from", "1.5,1.2,0", "--to", "9.5,4.4,0", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for want in ["length", "min clearance", "max curvature"] {
        assert!(stdout.contains(want), "{want}: {stdout}");
    }
    let text = std::fs::read_to_string(&out).unwrap();
    let file = cwa_path::PathFile::parse(&text, cwa_path::PathFormat::Toml).unwrap();
    let path = file.to_guide_path().unwrap();
    let end = path.position(path.length_m());
    assert!((end.x - 9.5).abs() < 1e-9 && (end.y - 4.4).abs() < 1e-9);

    // A margin the 0.8 m door cannot keep, and a goal in the wall: exit 1,
    // the reason on stderr, no file.
    for (args, reason) in [
        (
            vec!["--to", "9.5,4.4,0", "--margin-m", "0.1"],
            "no way found",
        ),
        (
            vec!["--to", "6.0,2.575,0"],
            "the goal (6.00, 2.58) is occupied",
        ),
    ] {
        let bad = dir.join("refused.toml");
        let o = cwa()
            .args(["path", "plan", "--map"])
            .arg(&map)
            .args(["--from", "1.5,1.2,0"])
            .args(&args)
            .arg("--out")
            .arg(&bad)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{stderr}");
        assert!(stderr.contains(reason), "{reason}: {stderr}");
        assert!(!bad.exists(), "a refusal wrote {}", bad.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
}
