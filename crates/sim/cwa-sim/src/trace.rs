//! The per-step trace of a run and its CSV form.

use cwa_control::{Mode, Status};
use std::fmt::Write;

/// One row of the trace: the state at `t_s`, the stick, and the command the
/// controller gave for the step that follows.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceRow {
    /// Time, s.
    pub t_s: f64,
    /// x, m.
    pub x_m: f64,
    /// y, m.
    pub y_m: f64,
    /// Heading, rad, in (−π, π].
    pub heading_rad: f64,
    /// Commanded speed, m/s.
    pub v_mps: f64,
    /// Commanded turn rate, rad/s.
    pub omega_radps: f64,
    /// Commanded left wheel rim speed, m/s.
    pub left_mps: f64,
    /// Commanded right wheel rim speed, m/s.
    pub right_mps: f64,
    /// Velocity ratio `K = v_right/v_left` (eq. 3.2); NaN with the left
    /// wheel at rest (an empty CSV cell).
    pub velocity_ratio: f64,
    /// The per-wheel limit scaled the command down.
    pub wheel_limited: bool,
    /// Desired point's arc length, m.
    pub s_d_m: f64,
    /// Signed lateral error, m, positive left of the path's forward direction.
    pub lateral_error_m: f64,
    /// Distance from the chair to its desired point, `‖l‖ = ‖R − R_d‖`, m
    /// (beyond a path's end the lateral error can be 0 while this is not).
    pub error_norm_m: f64,
    /// Elastic coefficient λ.
    pub lambda: f64,
    /// Stick forward value.
    pub fx: f64,
    /// Stick sideways value.
    pub fy: f64,
    /// Mode.
    pub mode: Mode,
    /// In the singular region.
    pub singular: bool,
    /// Turn rate saturated at ω_max.
    pub saturated: bool,
    /// Approach/lateral-demand limit active.
    pub limited: bool,
    /// Heading relative to the path's forward tangent, rad.
    pub delta_theta_rad: f64,
    /// Commanded curvature, 1/m.
    pub curvature_per_m: f64,
    /// The controller's status (`ok`, `end`, `invalid-stick`,
    /// `emergency-stop` in the CSV).
    pub status: Status,
    /// The desired point was reset to the nearest path point (4.3.3).
    pub reset: bool,
    /// Shortest distance from the footprint to an obstacle, m (NaN: none).
    pub min_clearance_m: f64,
    /// The footprint touches or overlaps an obstacle.
    pub collided: bool,
    /// Obstacle force in the chair frame (section 5.4.1).
    pub f_ob_in_chair: [f64; 2],
    /// Feedback force `F_FB = F_pe + F_ob`, saturated, chair frame (thesis note 13).
    pub f_fb_in_chair: [f64; 2],
    /// Footprint front border to the target line, m (NaN: no line).
    pub front_to_target_m: f64,
    /// The case of Fig. 3.22 inside the singular region (1–4; 0 outside it
    /// or with no push).
    pub singular_case: u8,
    /// In danger: an echo inside the security region `r_s` (section 5.4.1,
    /// Fig. 5.10).
    pub danger: bool,
}

/// The CSV header (the first 14 columns are the stable interface).
pub const TRACE_HEADER: &str = "t_s,x_m,y_m,heading_rad,v_mps,omega_radps,s_d_m,lateral_error_m,lambda,fx,fy,mode,singular,saturated,limited,delta_theta_rad,curvature_per_m,status,reset,min_clearance_m,collided,f_ob_x,f_ob_y,f_fb_x,f_fb_y,front_to_target_m,singular_case,danger,left_mps,right_mps,velocity_ratio,wheel_limited,error_norm_m";

/// A number for the CSV: empty when not finite (no obstacle, no line).
fn num(v: f64) -> String {
    if v.is_finite() {
        v.to_string()
    } else {
        String::new()
    }
}

/// Every sensor's reading at each update (`sensors.csv`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SensorLog {
    /// `(t_s, ranges)`; `None` is no echo.
    pub rows: Vec<(f64, Vec<Option<f64>>)>,
}

impl SensorLog {
    /// The CSV header for `n` sensors: `t_s,s00_m,…`.
    pub fn csv_header(n: usize) -> String {
        let mut out = String::from("t_s");
        for i in 0..n {
            let _ = write!(out, ",s{i:02}_m");
        }
        out.push('\n');
        out
    }

    /// Appends one update's CSV line to `out`, an empty cell for no echo.
    pub fn write_csv_row(out: &mut String, t_s: f64, ranges: impl Iterator<Item = Option<f64>>) {
        let _ = write!(out, "{t_s}");
        for e in ranges {
            out.push(',');
            if let Some(v) = e {
                let _ = write!(out, "{v}");
            }
        }
        out.push('\n');
    }

    /// CSV: `t_s,s00_m,…`, an empty cell for no echo.
    pub fn to_csv(&self) -> String {
        let n = self.rows.first().map_or(0, |r| r.1.len());
        let mut out = Self::csv_header(n);
        for (t, r) in &self.rows {
            Self::write_csv_row(&mut out, *t, r.iter().copied());
        }
        out
    }
}

/// A whole trace.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    /// The rows in time order.
    pub rows: Vec<TraceRow>,
}

impl TraceRow {
    /// Appends the row's CSV line (with its newline) to `out`. Numbers use
    /// Rust's shortest round-trip form, so equal runs give equal bytes.
    pub fn write_csv(&self, out: &mut String) {
        let r = self;
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.t_s,
            r.x_m,
            r.y_m,
            r.heading_rad,
            r.v_mps,
            r.omega_radps,
            r.s_d_m,
            r.lateral_error_m,
            r.lambda,
            r.fx,
            r.fy,
            r.mode.as_str(),
            u8::from(r.singular),
            u8::from(r.saturated),
            u8::from(r.limited),
            r.delta_theta_rad,
            r.curvature_per_m,
            r.status.as_str(),
            u8::from(r.reset),
            num(r.min_clearance_m),
            u8::from(r.collided),
            r.f_ob_in_chair[0],
            r.f_ob_in_chair[1],
            r.f_fb_in_chair[0],
            r.f_fb_in_chair[1],
            num(r.front_to_target_m),
            r.singular_case,
            u8::from(r.danger),
            r.left_mps,
            r.right_mps,
            num(r.velocity_ratio),
            u8::from(r.wheel_limited),
            r.error_norm_m
        );
    }
}

impl Trace {
    /// The CSV text: header, then one line per row.
    pub fn to_csv(&self) -> String {
        let mut out = String::with_capacity(self.rows.len() * 200 + 300);
        out.push_str(TRACE_HEADER);
        out.push('\n');
        for r in &self.rows {
            r.write_csv(&mut out);
        }
        out
    }
}
