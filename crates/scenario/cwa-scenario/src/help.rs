//! `cwa sim --help`'s after-text: the scenario format, written from the
//! code's own lists (the `chair` preset's serde form for `[controller]`,
//! the bounds of [`limits`]) so that it cannot drift from the schema.

use crate::limits;

const BEFORE_CONTROLLER: &str = r#"SCENARIO FORMAT (TOML; unknown keys are errors)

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
  # accel_max_mps2, wheel_max_mps (either wheel's rim speed; a command
  # beyond it is scaled down, curvature kept), track_width_m,
  # wheel_radius_m: the command is also traced as wheel
  # speeds (left_mps, right_mps) and the velocity ratio K (eq. 3.2)

"#;

const AFTER_CONTROLLER: &str = r#"  [input]                      # stick keyframes, each held until the next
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
  # map = "../maps/ward.yaml"  # a ROS map_server map: its occupied cells are obstacles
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
                      danger (an echo inside the security region r_s),
                      left_mps,right_mps,velocity_ratio,wheel_limited
                      (streamed to disk as the run goes: any duration fits)
  DIR/summary.json    duration_s, distance_m, final_lateral_error_m,
                      max_abs_lateral_error_m, singular_steps, singular_entries,
                      danger_steps, first_danger_t_s, emergency_stops,
                      wheel_limited_steps, reached_end, ...
  DIR/trajectory.png  guide path thin, driven path thick, start and end marked,
                      obstacles and lines
  DIR/sensors.csv     t_s,s00_m..s23_m (empty: no echo), with [sim] sensors_csv
"#;

/// `cwa sim --help`'s after-text: the scenario format, with the
/// `[controller]` keys written out from the `chair` preset's own serde
/// form, and the bounds on every number.
pub fn help() -> String {
    let mut s = String::from(BEFORE_CONTROLLER);
    s.push_str("  [controller]\n");
    s.push_str(&format!(
        "  preset = \"chair\"             # {} | a preset file (*.toml)\n",
        cwa_control::PRESET_NAMES.join(" | ")
    ));
    s.push_str("  mode = \"elastic\"             # free | constrained | elastic | auto\n");
    s.push_str("  # Any value of the preset may be overridden by the same key. The chair\n");
    s.push_str("  # preset's values, every key there is (angles in degrees; 0 switches an\n");
    s.push_str("  # optional bound off; desired_point.bias follows desired_point.source\n");
    s.push_str("  # unless set too, and a mismatched pair runs with a warning on stderr):\n");
    let chair = cwa_control::preset("chair").map(|p| p.epc);
    let text = chair
        .ok()
        .and_then(|p| toml::to_string(&p).ok())
        .unwrap_or_default();
    let mut table = String::new();
    for line in text.lines().filter(|l| !l.trim().is_empty()) {
        if line.starts_with('[') {
            table = line.trim_matches(|c| c == '[' || c == ']').to_string();
            continue;
        }
        let key = if table.is_empty() {
            line.to_string()
        } else {
            format!("{table}.{line}")
        };
        s.push_str(&format!("  #   {key}\n"));
    }
    s.push_str("  #   law: epc | brent | nonlinear | samson; desired_point.source:\n");
    s.push_str("  #   projection | integrated; desired_point.bias: thesis | projection\n");
    s.push_str("  # e.g.  gains = { p = 9.0 }   or   [controller.singular] guard = false\n\n");
    s.push_str(AFTER_CONTROLLER);
    s.push_str(&format!(
        "\nBOUNDS (a wheelchair world is a few km across, a run a day at most)
  coordinates |x|, |y| <= {} m; path length <= {} m, <= {} control points;
  obstacle sizes <= {} m, <= {} obstacles and lines; |heading_deg| <= 3600;
  dt_s in [{}, {}] s; duration_s in (0, {}] s, <= {} steps;
  <= {} keyframes, |fx|, |fy| <= {}; <= {} sensors at <= {} Hz, <= {} rays a beam;
  names <= {} characters, no control characters; input files <= {} bytes.
",
        limits::MAX_COORDINATE_M,
        limits::MAX_PATH_LENGTH_M,
        limits::MAX_CONTROL_POINTS,
        limits::MAX_OBSTACLE_SIZE_M,
        limits::MAX_OBSTACLES,
        limits::DT_RANGE_S.0,
        limits::DT_RANGE_S.1,
        limits::MAX_DURATION_S,
        limits::MAX_STEPS,
        limits::MAX_KEYFRAMES,
        limits::MAX_STICK,
        limits::MAX_SENSORS.0,
        limits::MAX_SENSORS.1,
        limits::MAX_SENSORS.2,
        limits::MAX_NAME_CHARS,
        crate::files::MAX_INPUT_BYTES,
    ));
    s
}
