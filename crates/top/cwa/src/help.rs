//! The long help texts, built from the code's own lists (presets,
//! comparisons) so that they cannot drift from it. The scenario format's
//! is [`cwa_scenario::help`], the comparisons' [`cwa_compare::help`], the
//! ROS 2 node's `cwa_session::ros2::help`.

/// `cwa --help`'s after-text: the presets and the comparisons.
pub fn top() -> String {
    format!(
        "PRESETS (cwa sim --help for the scenario format)\n  {}\n\nCOMPARISONS (cwa compare --help)\n  {}\n",
        cwa_control::PRESET_NAMES.join(", "),
        cwa_compare::COMPARISONS.join(", ")
    )
}

/// `cwa experiment --help`: the protocol format, the drivers and the files.
pub fn experiment() -> String {
    "PROTOCOLS (examples/protocols/: lab-task.toml, case1-wall.toml, case2-obstacle.toml)
  A protocol file (TOML) names its scenario (relative to the file), the drivers' intent
  (follow-path | stop-at-line | pass-obstacle), trials_per_condition (default 5), order
  (blocked: the conditions as listed, each one's trials in a row; rotated: the list rotated
  by one per subject), and:
    [[conditions]]  name, description, vision = bool, force_feedback = bool, mode (optional)
    [end]           max_duration_s, on_collision (default true), at_rest_s, on_target
    [measure]       obstacle (min_distance_m is measured to it), oscillation_band_m (0.05)
    [target]        one of: cross_line = LINE | pass_line = LINE | reach = { x_m, y_m, radius_m }
    [driver]        overrides of the virtual population, FIELD = { mean, sd, min, max }
  The scenario's [input] is not used: the driver drives.

VIRTUAL DRIVERS
  A seeded model of a user for piloting a study. The condition makes only what the driver
  perceives (vision: seen positions with a small bias; without: dead reckoning and a remembered
  scene; force feedback: the stick's force at the hand); one policy, blind to the condition,
  closes the loop on that percept with a reaction delay, gains and motor noise. Each subject
  draws its own parameters (or takes fitted ones, --population). A model for piloting,
  not a claim about people (see the cwa-experiment crate docs).

FILES
  run:     DIR/trials.csv (protocol,condition,subject,trial,seed,travel_time_s,parallel_move,
           normal_move,min_distance_m,collided,contact,target_unreached,oscillations,danger_time_s,
           outcome,cycles), DIR/traces.parquet (every 10th cycle; --trace-every), DIR/manifest.json,
           DIR/scene.json; with --shard K/N also DIR/shard.json (merge joins the parts)
  fit:     population.toml ([[subject]] params and se), for run --population
  analyze: DIR/stats.csv, DIR/ttests.csv, DIR/*.png, DIR/report.md
"
    .to_string()
}
