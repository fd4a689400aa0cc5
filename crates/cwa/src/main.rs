//! `cwa`: the Collaborative Wheelchair Assistant's command line.
//!
//! Without a subcommand it runs the built-in demo scenario on the simulated
//! chair and says where the outputs are.

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use cwa_sim::{run, write_outputs, Scenario};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

mod plot_force;
mod tune;

const SCENARIO_HELP: &str = r#"SCENARIO FORMAT (TOML; unknown keys are errors)

  name = "Follow the path from an off-path start"

  [path]                       # one of: control_points (metres) or file
  control_points = [[0.0, 0.0], [4.0, 0.0], [8.0, 2.0], [12.0, 2.0]]
  # file = "corridor.toml"     # a path file, relative to the scenario

  [start]
  x_m = 0.0
  y_m = 0.8
  heading_deg = 0.0

  [chair]                      # limits; defaults from the preset
  v_max_mps = 1.0
  omega_max_radps = 1.0
  # accel_max_mps2, track_width_m, wheel_radius_m, ref_offset_m

  [controller]
  preset = "chair"             # chair | chair-nonlinear | thesis-ch3 | thesis-h2 | thesis-nonlinear
  mode = "elastic"             # free | constrained | elastic | auto
  # overrides: p, d, beta, fx_max, fy_max, deadband, singular_deg (half-width
  # of the singular region round 90°, default 10), singular_hysteresis_deg,
  # singular_turn_radps, singular_guard (default true; false = the literal
  # law, which re-enters the region), lambda_min, lambda_max,
  # bias ("thesis"|"projection"; follows desired_point unless set too:
  # a mismatched pair is accepted with a warning on stderr),
  # approach_limit_deg, approach_gain_per_m, lateral_demand_max_per_m
  # (0 = off), auto_speed_mps, law ("epc"|"brent"|"nonlinear"|"samson"),
  # f_m, threshold, decay_per_m, ts_m (nonlinear EPC), desired_point
  # ("projection"|"integrated"), reset_angle_deg, reset_every_n (0 = off).
  # P = p·I, D = d·I; presets also: chair-nonlinear, thesis-nonlinear.

  [input]                      # stick keyframes, each held until the next
  keyframes = [
    { t_s = 0.0,  fx = 10.0, fy = 0.0 },
    { t_s = 10.0, fx = 10.0, fy = 5.0 },
  ]
  # interpolation = "linear"   # default "hold"

  [sim]
  dt_s = 0.01
  duration_s = 30.0
  # stop_at_end = true         # end the run once stopped at the path's end

  [world]                      # optional: obstacles and lines (section 5.5)
  obstacles = [
    { name = "bin", shape = "circle", x_m = 4.0, y_m = 0.45, radius_m = 0.3 },
    { name = "wall", shape = "rectangle", x_m = 8.0, y_m = 0.0, length_m = 0.2, width_m = 3.0, angle_deg = 0.0 },
    { name = "table", shape = "polygon", points = [[2.0, 2.0], [3.0, 2.0], [3.0, 3.0]] },
  ]
  lines = [{ name = "target", from = [7.6, -1.5], to = [7.6, 1.5] }]
  target_line = "target"
  # [footprint] length_m, width_m, offset_m
  # [sensors] count, spacing_deg, mount_radius_m, min_range_m, max_range_m,
  #   beam_width_deg, rays_per_beam, update_hz, noise_sigma_m, dropout_probability, seed
  # [obstacle_force] curve ("linear"|"hyperbola"|"hybrid"), r_s_m, lw_m, cr_m,
  #   f_max, h_max_m, k_per_m, a_linear
  # [disturbance] curvature_sigma_per_m, seed   (plant noise, section 4.2)
  # [sim] sensors_csv = true  writes DIR/sensors.csv

  [expect]                     # optional; checked with --check
  # reached_end, final_abs_lateral_error_m_below, max_abs_lateral_error_m_below,
  # max_abs_lateral_error_m_above, singular_steps_at_least, singular_steps_at_most,
  # singular_entries_at_most, danger (true: the chair must be in danger at some time),
  # backward_distance_m_above, final_lateral_error_m_between = [lo, hi],
  # collided, min_clearance_m_above, final_front_to_target_m_below

Stick values are in the controller's force units: v = v_max · fx / fx_max,
saturated, negative for backward; fy > 0 pushes to the chair's left.

OUTPUTS
  DIR/trace.csv       t_s,x_m,y_m,heading_rad,v_mps,omega_radps,s_d_m,
                      lateral_error_m,lambda,fx,fy,mode,singular,saturated,...,
                      min_clearance_m,collided,f_ob_x,f_ob_y,f_fb_x,f_fb_y,
                      front_to_target_m,singular_case (Fig. 3.22, 1-4),
                      danger (an echo inside the security region r_s)
  DIR/summary.json    duration_s, distance_m, final_lateral_error_m,
                      max_abs_lateral_error_m, singular_steps, singular_entries,
                      danger_steps, first_danger_t_s, reached_end, ...
  DIR/trajectory.png  guide path thin, driven path thick, start and end marked,
                      obstacles and lines
  DIR/sensors.csv     t_s,s00_m..s23_m (empty: no echo), with [sim] sensors_csv
"#;

const COMPARE_HELP: &str = r#"COMPARISONS
  fig3-28  old (Brent's original) vs new EPC under a switching sideways push
  fig3-20  initial angular error vs distance to reach the path
  fig4-3   the nonlinear EPC's steady restoring force vs distance
  fig4-7   linear vs nonlinear EPC under a steady full push (Figs. 4.5, 4.7)
  fig4-6   the nearest-point reset on a sharp bend
  eq3-26   the steady offset under a sideways push on arcs, each desired-point/bias pairing
  samson   Samson's controller vs the new EPC on a curve, centre of curvature included
  h2-disturbance  the H2 cost under a seeded disturbance: a grid of gains, and equal effort

Each runs with the thesis's presets (setting "thesis") and with the chair presets
and their physical limits ("chair"), over a small grid round the reconstruction.
The report states which claims hold, with the numbers, and how each is decided.
Every simulating comparison also checks that no run with the exit guard enters the
singular region more than once per start or push reversal.

COMPARISON FILE (TOML)
  comparison = "fig4-7"          # or "all"
  settings = ["thesis", "chair"]
"#;

const DEMO: &str = include_str!("../../../examples/scenarios/01_follow_from_offset.toml");

#[derive(Parser)]
#[command(
    name = "cwa",
    version,
    about = "Collaborative Wheelchair Assistant: the Elastic Path Controller on a simulated chair."
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate a scenario file and write trace.csv, summary.json and trajectory.png.
    #[command(after_help = SCENARIO_HELP)]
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
    #[command(after_help = COMPARE_HELP)]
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
    /// Run the built-in demo scenario (what `cwa` does with no subcommand).
    Demo {
        /// Output directory.
        #[arg(long, default_value = "out/demo")]
        out: PathBuf,
    },
}

#[derive(Subcommand)]
enum PlotCommand {
    /// The three obstacle-force curves (Figs. 5.11-5.13) with H_min, H_max and r_s marked.
    ObstacleForce {
        /// Security-region radius r_s, m.
        #[arg(long, default_value_t = 1.5)]
        r_s: f64,
        /// Effective length of the chair L_w (VCP to its border), m.
        #[arg(long, default_value_t = 0.55)]
        lw: f64,
        /// Clearance C_r, m.
        #[arg(long, default_value_t = 0.1)]
        cr: f64,
        /// Largest force F_max.
        #[arg(long, default_value_t = 2.5)]
        fmax: f64,
        /// Junction of hyperbola and line H_max, m.
        #[arg(long, default_value_t = 1.0)]
        hmax: f64,
        /// Slope k (< 0) of the line, per metre.
        #[arg(long, default_value_t = -2.0, allow_negative_numbers = true)]
        k: f64,
        /// a of the linear curve (its force at d = 0).
        #[arg(long, default_value_t = 5.0)]
        a: f64,
        /// The PNG to write.
        #[arg(long, default_value = "out/obstacle-force.png")]
        out: PathBuf,
        /// Also write the sampled curves (d_m,linear,hyperbola,hybrid) to this CSV.
        #[arg(long)]
        csv: Option<PathBuf>,
    },
}

#[derive(Subcommand)]
enum TuneCommand {
    /// H2-optimal gains (section 4.2): P̃, F̃, P, D, the closed-loop H2 norm and damping.
    #[command(
        after_help = "The H2 problem is not scale-free: eps = 0.01 gives P ~ 100 per unit^2, far too stiff for a chair in metres.\n--for-chair picks eps from the chair's limits so that the return from l_ref asks for at most the chair's sharpest turn\n(p = (omega_max/v_max)/l_ref, eps = 1/sqrt(p^2 - 1)), and scales the gains for lambda = 0.5, the value near the path.\nThe disturbance demo is `cwa compare h2-disturbance`."
    )]
    H2 {
        /// The perturbation ε of eq. 4.3.
        #[arg(long, default_value_t = 0.01, allow_negative_numbers = true)]
        epsilon: f64,
        /// Pick ε from the chair's limits instead (see below).
        #[arg(long)]
        for_chair: bool,
        /// --for-chair: largest speed, m/s.
        #[arg(long, default_value_t = 1.0)]
        v_max: f64,
        /// --for-chair: largest turn rate, rad/s.
        #[arg(long, default_value_t = 1.0)]
        omega_max: f64,
        /// --for-chair: the offset whose return may ask for the sharpest turn, m.
        #[arg(long, default_value_t = 0.8)]
        l_ref: f64,
        /// --for-chair: the steady offset of a full push the written preset keeps (sets β), m.
        #[arg(long, default_value_t = 1.0)]
        l_max: f64,
        /// Sweep ε from 0.1 to 0.001: a table and a PNG of gain against H2 norm.
        #[arg(long, conflicts_with_all = ["write", "for_chair"])]
        sweep: bool,
        /// Write the gains as a controller preset file that `cwa sim` accepts.
        #[arg(long)]
        write: Option<PathBuf>,
        /// Output directory of --sweep.
        #[arg(long, default_value = "out/tune")]
        out: PathBuf,
    },
}

fn simulate(scenario: &Scenario, out: &Path, check: bool) -> Result<()> {
    for w in scenario.warnings() {
        eprintln!("{w}");
    }
    let result = run(scenario);
    let files = write_outputs(out, scenario, &result)
        .with_context(|| format!("writing outputs to {}", out.display()))?;
    let s = &result.summary;
    println!("{}", scenario.name);
    println!(
        "  {:.1} s, {:.2} m driven, final lateral error {:+.4} m, max |error| {:.3} m, {} singular steps, reached end: {}",
        s.duration_s, s.distance_m, s.final_lateral_error_m, s.max_abs_lateral_error_m, s.singular_steps, s.reached_end
    );
    println!("  trace:      {}", files.trace_csv.display());
    println!("  summary:    {}", files.summary_json.display());
    println!("  trajectory: {}", files.trajectory_png.display());
    if check {
        match &scenario.expect {
            None => bail!("--check: the scenario has no [expect] table"),
            Some(e) => {
                let failures = e.failures(s);
                if !failures.is_empty() {
                    bail!("expectations failed:\n  - {}", failures.join("\n  - "));
                }
                println!("  expectations: all hold");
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
        Some(Command::Plot {
            what:
                PlotCommand::ObstacleForce {
                    r_s,
                    lw,
                    cr,
                    fmax,
                    hmax,
                    k,
                    a,
                    out,
                    csv,
                },
        }) => {
            let p = cwa_world::ForceCurveParams {
                r_s_m: r_s,
                lw_m: lw,
                cr_m: cr,
                f_max: fmax,
                h_max_m: hmax,
                k_per_m: k,
                a_linear: a,
                ..Default::default()
            };
            plot_force::obstacle_force(&p, &out, csv.as_ref())
        }
        Some(Command::Tune {
            what:
                TuneCommand::H2 {
                    epsilon,
                    for_chair,
                    v_max,
                    omega_max,
                    l_ref,
                    l_max,
                    sweep,
                    write,
                    out,
                },
        }) => tune::h2(&tune::H2Options {
            epsilon,
            for_chair,
            v_max_mps: v_max,
            omega_max_radps: omega_max,
            l_ref_m: l_ref,
            l_max_m: l_max,
            sweep,
            write,
            out,
        }),
        Some(Command::Compare {
            name,
            file,
            out,
            settings,
        }) => compare(name, file, &out, &settings),
        None => demo(Path::new("out/demo")),
    }
}

fn compare(name: Option<String>, file: Option<PathBuf>, out: &Path, settings: &str) -> Result<()> {
    use cwa_compare::{ComparisonFile, Setting, COMPARISONS};
    let (name, settings) = match file {
        Some(f) => {
            let text =
                std::fs::read_to_string(&f).with_context(|| format!("reading {}", f.display()))?;
            let cf = ComparisonFile::parse(&text, &f.display().to_string())?;
            (cf.comparison, cf.settings)
        }
        None => {
            let s = match settings {
                "thesis" => vec![Setting::Thesis],
                "chair" => vec![Setting::Chair],
                _ => vec![Setting::Thesis, Setting::Chair],
            };
            (name.unwrap_or_else(|| "all".into()), s)
        }
    };
    let names: Vec<&str> = if name == "all" {
        COMPARISONS.to_vec()
    } else {
        vec![name.as_str()]
    };
    let mut results = Vec::new();
    for n in &names {
        for &s in &settings {
            let c = cwa_compare::run(n, s)?;
            let held = c.claims.iter().filter(|c| c.holds).count();
            println!(
                "{n} ({}): {held} of {} claims hold",
                s.as_str(),
                c.claims.len()
            );
            for cl in c.claims.iter().filter(|c| !c.holds) {
                println!("  does not hold: {} ({})", cl.text, cl.evidence);
            }
            results.push(c);
        }
    }
    let report = cwa_compare::write_report(out, &results)?;
    println!("report: {}", report.display());
    Ok(())
}

fn demo(out: &Path) -> Result<()> {
    let sc = Scenario::parse(
        DEMO,
        "examples/scenarios/01_follow_from_offset.toml (built in)",
        None,
    )?;
    println!("Demo: the simulated chair follows a guide path from an off-path start (Elastic Mode, `chair` preset).");
    simulate(&sc, out, false)?;
    println!(
        "Run `cwa sim --help` for the scenario format; more scenarios are in examples/scenarios/."
    );
    Ok(())
}

fn main() -> ExitCode {
    match main_result() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
