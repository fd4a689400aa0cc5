//! `cwa`: the Collaborative Wheelchair Assistant's command line.
//!
//! Without a subcommand it serves the live system on the built-in
//! simulated chair (`cwa serve` with its defaults): the GUI, the link and
//! the recording, and says where they are.

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use cwa_scenario::Scenario;
use cwa_sim::simulate_into;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Prints a line on stdout; a closed stdout (`cwa … | head -1`) ends the
/// printing quietly instead of a panic.
macro_rules! say {
    ($($t:tt)*) => {
        cwa_session::say(format_args!($($t)*))
    };
}

mod experiment;
mod help;
mod path_cmd;
mod plan_cmd;
mod plot_force;
mod stats_cmd;
mod tune;

const DEMO: &str = include_str!("../../../../examples/scenarios/01_follow_from_offset.toml");

#[derive(Parser)]
#[command(
    name = "cwa",
    version,
    about = "Collaborative Wheelchair Assistant: the Elastic Path Controller on a simulated chair.\nWith no subcommand: the live system and its GUI at http://127.0.0.1:8080 until Ctrl-C.",
    after_help = help::top()
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Run the controller in real time on the simulated chair, with the link
    /// server for a joystick computer (docs/PROTOCOL.md). Runs until SIGINT,
    /// SIGTERM or --duration-s; the chair is brought to rest first.
    #[command(
        after_help = "The scenario file is the one `cwa sim` reads: its path, start, chair, controller, world,\nsensors and obstacle force set up the session. Its [input] and [sim] tables are not used.\nWith no file, a built-in lab scenario is served: a path through a 0.8 m doorway with a bin\nbeside it (examples/scenarios/08_obstacle_before_doorway.toml).\n\nOn start, stdout shows `link listening on HOST:PORT`, `http listening on http://HOST:PORT` and\n`open http://HOST:PORT/?token=TOKEN` (port 0 picks a free port): open that address; the run's token is\nneeded for everything but the page itself (docs/SECURITY.md). GET /state returns the state as JSON\n(Authorization: Bearer TOKEN); /ws streams it. The joystick takes the token from CWA_TOKEN or\n--token-file. Nothing listens beyond loopback without --remote (TLS; prints `tls fingerprint sha256:HEX`). A status\nline a second goes to stderr. Safety: stale input (no valid frame for --stale-ms, or the link\nlost), a neutral stick, the switch-on inhibit, one driver at a time, bad frames: see\ndocs/PROTOCOL.md."
    )]
    Serve(cwa_session::ServeOptions),
    /// Measure the live system's timing, each figure beside its floor in
    /// the same run: the loop's period jitter at 100 Hz and 1 kHz beside a
    /// bare loop (idle, then both cores loaded), and the link's latency
    /// over loopback beside a bare TCP echo; a soak of a busy session.
    Bench(cwa_bench::BenchArgs),
    /// Run a recorded session's inputs through the same cycle on the simulated chair and compare
    /// every command bit for bit: prints `bit-identical (N cycles)` and exits 0, or the first cycle
    /// that differs, with both values, and exits 1.
    Replay {
        /// The recording (session.mcap).
        file: PathBuf,
        /// Also write the session's trace.csv, summary.json and
        /// trajectory.png here (as `cwa sim` does), when bit-identical.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Recordings: a finished copy of one a killed session left unfinished.
    Recording {
        #[command(subcommand)]
        what: RecordingCommand,
    },
    /// The joystick computer's client: send the stick to `cwa serve` and read the feedback force.
    #[command(
        after_help = "--input evdev[:DEVICE]  a Linux force-feedback joystick (default: the first under /dev/input with\n                      ABS_X, ABS_Y and FF_CONSTANT). Axes by thesis note 12: full deflection is the full stick.\n                      One FF_CONSTANT effect plays the feedback force. A missing device is named.\n--input keyboard      the terminal's arrow keys: up/down forward/back, left/right sideways, 1-9/0 level\n                      10-100 % (default 50 %), space neutral, q quit. A held key repeats; 0.6 s after\n                      the last repeat the axis returns to neutral.\n--input script:FILE  a TOML script: rate_hz (50-1000), duration_s, keyframes = [{ t_s, fx, fy }, ...]\n                      (each held until the next, controller units), at_end = \"neutral\" | \"hold\" | \"silent\" |\n                      \"disconnect\". With neutral, hold and silent the client stays until SIGINT or SIGTERM.\nA refused client exits non-zero and prints the server's reason. A failing input sends neutral and closes.\nA script whose keyframes pass the server's full stick (the welcome's fx_max, fy_max) is refused before it drives.\n\nThe run's token: --token-file FILE (mode 0600), or the environment variable CWA_TOKEN (the token in the\n`open …/?token=TOKEN` line of `cwa serve`). A remote server (`cwa serve --remote`): --tls --pin sha256:HEX."
    )]
    Joystick(cwa_session::joystick::JoystickArgs),
    /// Simulate a scenario file and write trace.csv, summary.json and trajectory.png.
    #[command(after_help = cwa_scenario::help::help())]
    Sim {
        /// The scenario (TOML).
        scenario: PathBuf,
        /// Output directory (created if missing).
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Also check the scenario's [expect] table; exit non-zero if it fails.
        #[arg(long)]
        check: bool,
    },
    /// Reproduce the thesis's comparison figures and write PNGs and REPORT.md.
    #[command(after_help = cwa_compare::help())]
    Compare {
        /// A comparison name (fig3-28, fig3-20, eq3-26, fig4-3, fig4-7, fig4-6, samson, h2-disturbance) or `all`.
        #[arg(required_unless_present = "file")]
        name: Option<String>,
        /// A comparison file (TOML: comparison = "...", settings = ["thesis", "chair"]).
        #[arg(long, conflicts_with = "name")]
        file: Option<PathBuf>,
        /// Output directory.
        #[arg(long, default_value = "out/compare")]
        out: PathBuf,
        /// Which settings: thesis, chair or both.
        #[arg(long, default_value = "both", value_parser = ["thesis", "chair", "both"])]
        settings: String,
        /// After the report, exit 1 naming each claim that does not hold.
        #[arg(long)]
        strict: bool,
    },
    /// The user studies (sections 3.8, 5.5): protocols run by virtual drivers or people,
    /// their metrics, statistics, figures and reports.
    #[command(after_help = help::experiment())]
    Experiment {
        #[command(subcommand)]
        what: experiment::ExperimentCommand,
    },
    /// The controller as a ROS 2 node: the live loop with ROS 2 as its base, sensors and stick
    /// (cmd_vel, odom, joy, sonar Range or LaserScan; guide path, desired pose, lateral error,
    /// feedback force, diagnostics). Serves /state and records session.mcap as `cwa serve`.
    #[cfg(feature = "ros2")]
    #[command(after_help = cwa_session::ros2::help())]
    Ros2(cwa_session::ros2::Ros2Args),
    /// The simulator standing in for the robot on ROS 2: follows cmd_vel, publishes odom and
    /// the sonar, and with --joy-script a scripted sensor_msgs/Joy.
    #[cfg(feature = "ros2")]
    #[command(name = "ros2-sim")]
    Ros2Sim(cwa_session::ros2::Ros2SimArgs),
    /// The ROS 2 node and its simulator: this `cwa` was built without them (build with
    /// `--features ros2`).
    #[cfg(not(feature = "ros2"))]
    #[command(name = "ros2", aliases = ["ros2-sim"], disable_help_flag = true)]
    Ros2 {
        /// Ignored.
        #[arg(trailing_var_arg = true, allow_hyphen_values = true, hide = true)]
        rest: Vec<String>,
    },
    /// Statistics of the user studies, with MATLAB's semantics.
    Stats {
        #[command(subcommand)]
        what: StatsCommand,
    },
    /// Guide-path files: walk-through programming from a trace or a recording, or planned on a map.
    Path {
        #[command(subcommand)]
        what: PathCommand,
    },
    /// Draw figures.
    Plot {
        #[command(subcommand)]
        what: PlotCommand,
    },
    /// Tune the EPC's gains.
    Tune {
        #[command(subcommand)]
        what: TuneCommand,
    },
    /// Run the built-in demo scenario offline and write its outputs. (With no subcommand, `cwa`
    /// serves the GUI on the simulated chair, as `cwa serve` does.)
    Demo {
        /// Output directory.
        #[arg(long, default_value = "out/demo")]
        out: PathBuf,
    },
}

#[derive(Subcommand)]
enum RecordingCommand {
    /// Writes a finished, indexed copy of a recording a killed session left unfinished (or of a damaged one, leaving out each chunk whose CRC disagrees), saying what it left out.
    Recover {
        /// The recording (session.mcap).
        input: PathBuf,
        /// The finished copy to write.
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Subcommand)]
enum StatsCommand {
    /// The two-sample t-test of MATLAB's ttest2: pooled (equal) or Welch–Satterthwaite
    /// (unequal) variance, p from Student's t; prints t, df, p and the decision h.
    Ttest2(stats_cmd::TTestOptions),
}

#[derive(Subcommand)]
enum PathCommand {
    /// Make a path file of a driven trail (section 3.4): the x_m, y_m columns of a trace.csv
    /// (cwa sim, cwa replay --out) or the poses of a session.mcap, thinned to one control
    /// point every M metres (the thesis's method) or least-squares fitted.
    FromTrace {
        /// trace.csv or session.mcap.
        trace: PathBuf,
        /// Spacing of the control points, m.
        #[arg(long, default_value_t = 0.5)]
        every_m: f64,
        /// Fit this many control points instead of thinning.
        #[arg(long)]
        fit: Option<usize>,
        /// The fit's smoothing weight μ ≥ 0 (straighter for larger).
        #[arg(long, default_value_t = 0.0)]
        smooth: f64,
        /// The path file to write (.toml or .json), atomically.
        #[arg(long)]
        out: PathBuf,
    },
    /// Plan a forward guide path on a map (ROS map_server YAML + PGM/PNG) from a pose to a pose:
    /// hybrid A* over the chair's footprint, a cubic B-spline fitted, then checked every 1 cm
    /// against the map's cells (curvature ≤ κ_max, footprint clearance ≥ margin). Prints the
    /// length, the least clearance and the largest curvature; a refusal exits 1 with the
    /// reason and writes nothing (docs/MAPS.md).
    Plan {
        /// The map's YAML file.
        #[arg(long)]
        map: PathBuf,
        /// The start: X,Y,HEADING_DEG in the map frame (m, m, degrees).
        #[arg(long, value_parser = plan_cmd::parse_pose, allow_hyphen_values = true)]
        from: cwa_plan::PlanPose,
        /// The goal: X,Y,HEADING_DEG (the heading is kept).
        #[arg(long, value_parser = plan_cmd::parse_pose, allow_hyphen_values = true)]
        to: cwa_plan::PlanPose,
        /// The path file to write (.toml or .json), atomically.
        #[arg(long)]
        out: PathBuf,
        /// Least distance from the footprint to any occupied or unknown cell, m (default 0.05).
        #[arg(long)]
        margin_m: Option<f64>,
        /// Largest curvature, 1/m (default ω_max / v_max of the chair limits).
        #[arg(long)]
        kappa_max_per_m: Option<f64>,
        /// A scenario file to take the footprint and the chair limits from.
        #[arg(long)]
        scenario: Option<PathBuf>,
    },
}

#[derive(Subcommand)]
enum PlotCommand {
    /// The three obstacle-force curves (Figs. 5.11-5.13) with H_min, H_max and r_s marked.
    ObstacleForce(plot_force::ForceArgs),
}

#[derive(Subcommand)]
enum TuneCommand {
    /// H2-optimal gains (section 4.2): P̃, F̃, P, D, the closed-loop H2 norm and damping.
    #[command(
        after_help = "The H2 problem is not scale-free: eps = 0.01 gives P ~ 100 per unit^2, far too stiff for a chair in metres.\n--for-chair picks eps from the chair's limits so that the return from l_ref asks for at most the chair's sharpest turn\n(p = (omega_max/v_max)/l_ref, eps = 1/sqrt(p^2 - 1)), and scales the gains for lambda = 0.5, the value near the path.\nThe disturbance demo is `cwa compare h2-disturbance`."
    )]
    H2(tune::H2Options),
}

fn simulate(scenario: &Scenario, out: &Path, check: bool) -> Result<()> {
    for w in scenario.warnings() {
        eprintln!("{w}");
    }
    let (outcome, files) =
        simulate_into(out, scenario).with_context(|| format!("running into {}", out.display()))?;
    let s = &outcome.summary;
    say!("{}", scenario.name());
    say!(
        "  {:.1} s, {:.2} m driven, final lateral error {:+.4} m, max |error| {:.3} m, {} singular steps, reached end: {}",
        s.duration_s, s.distance_m, s.final_lateral_error_m, s.max_abs_lateral_error_m, s.singular_steps, s.reached_end
    );
    say!("{files}");
    if check {
        match scenario.expect() {
            None => bail!("--check: the scenario has no [expect] table"),
            Some(e) => {
                let failures = s.failures(e);
                if !failures.is_empty() {
                    bail!("expectations failed:\n  - {}", failures.join("\n  - "));
                }
                say!("  expectations: all hold");
            }
        }
    }
    Ok(())
}

fn main_result() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Some(Command::Sim {
            scenario,
            out,
            check,
        }) => {
            let sc = Scenario::load(&scenario)?;
            simulate(&sc, &out, check)
        }
        Some(Command::Demo { out }) => demo(&out),
        Some(Command::Serve(o)) => Ok(cwa_session::serve(&o)?),
        Some(Command::Bench(a)) => Ok(cwa_bench::run(&a)?),
        Some(Command::Replay { file, out }) => replay(&file, out.as_deref()),
        Some(Command::Recording {
            what: RecordingCommand::Recover { input, out },
        }) => Ok(cwa_sim::recording::recover(&input, &out).map(|r| say!("{r}"))?),
        Some(Command::Joystick(a)) => Ok(cwa_session::joystick::joystick(&a)?),
        Some(Command::Experiment { what }) => experiment::experiment(&what),
        #[cfg(feature = "ros2")]
        Some(Command::Ros2(a)) => Ok(cwa_session::ros2::ros2(&a)?),
        #[cfg(feature = "ros2")]
        Some(Command::Ros2Sim(a)) => Ok(cwa_session::ros2::ros2_sim(&a)?),
        #[cfg(not(feature = "ros2"))]
        Some(Command::Ros2 { .. }) => bail!(
            "this cwa was built without ROS 2: build it with `cargo build --release --features ros2` (docs/ROS2.md)"
        ),
        Some(Command::Stats {
            what: StatsCommand::Ttest2(o),
        }) => stats_cmd::ttest(&o),
        Some(Command::Path {
            what:
                PathCommand::FromTrace {
                    trace,
                    every_m,
                    fit,
                    smooth,
                    out,
                },
        }) => path_cmd::from_trace(&trace, every_m, fit, smooth, &out),
        Some(Command::Path {
            what:
                PathCommand::Plan {
                    map,
                    from,
                    to,
                    out,
                    margin_m,
                    kappa_max_per_m,
                    scenario,
                },
        }) => plan_cmd::plan_path(&plan_cmd::PlanArgs {
            map: &map,
            from,
            to,
            out: &out,
            margin_m,
            kappa_max_per_m,
            scenario: scenario.as_deref(),
        }),
        Some(Command::Plot {
            what: PlotCommand::ObstacleForce(a),
        }) => a.run(),
        Some(Command::Tune {
            what: TuneCommand::H2(o),
        }) => tune::h2(&o),
        Some(Command::Compare {
            name,
            file,
            out,
            settings,
            strict,
        }) => compare(name.as_deref(), file.as_deref(), &settings, &out, strict),
        // The main job: the live system with its GUI on the simulated chair.
        None => Ok(cwa_session::serve(&cwa_session::ServeOptions::defaults())?),
    }
}

fn compare(
    name: Option<&str>,
    file: Option<&Path>,
    set: &str,
    out: &Path,
    strict: bool,
) -> Result<()> {
    let wanted = cwa_compare::ComparisonFile::of_args(name, file, set)?;
    let (names, settings) = (wanted.names(), &wanted.settings);
    let mut results = Vec::new();
    for n in &names {
        for &s in settings {
            let c = cwa_compare::run(n, s)?;
            say!("{}", cwa_compare::summary_lines(&c).join("\n"));
            results.push(c);
        }
    }
    let report = cwa_compare::write_report(out, &results)?;
    say!("report: {}", report.display());
    if strict {
        cwa_compare::all_hold(&results)?;
    }
    Ok(())
}

/// `cwa replay`: bit-identical or the first cycle that differs (an error,
/// exit 1).
fn replay(file: &Path, out: Option<&Path>) -> Result<()> {
    use cwa_sim::recording::{replay, replay_into, ReplayOutcome};
    let (outcome, written) = match out {
        Some(dir) => replay_into(file, dir)?,
        None => (replay(file)?, None),
    };
    say!("{outcome}");
    if let Some(o) = written {
        say!("wrote:\n{o}");
    }
    if let ReplayOutcome::Differs { cycle, .. } = outcome {
        if out.is_some() {
            say!("no outputs written: the replay is not the session");
        }
        bail!(
            "the replay differs from {} at cycle {cycle}",
            file.display()
        );
    }
    Ok(())
}

fn demo(out: &Path) -> Result<()> {
    let sc = Scenario::parse(
        DEMO,
        "examples/scenarios/01_follow_from_offset.toml (built in)",
        None,
    )?;
    say!("Demo: the simulated chair follows a guide path from an off-path start (Elastic Mode, `chair` preset).");
    simulate(&sc, out, false)?;
    say!(
        "Run `cwa sim --help` for the scenario format; more scenarios are in examples/scenarios/."
    );
    Ok(())
}

/// The error and its causes, each cause said once: the libraries' errors
/// often name their cause in their own text already (`FILE: No such
/// file`), and anyhow's `{:#}` would repeat it.
fn error_text(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let c = cause.to_string();
        if !text.contains(&c) {
            if !text.is_empty() {
                text.push_str(": ");
            }
            text.push_str(&c);
        }
    }
    text
}

fn main() -> ExitCode {
    match main_result() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", error_text(&e));
            ExitCode::FAILURE
        }
    }
}
