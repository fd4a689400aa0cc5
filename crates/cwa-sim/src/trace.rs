//! The per-step trace of a run and its CSV form.

use cwa_control::Mode;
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
    /// Desired point's arc length, m.
    pub s_d_m: f64,
    /// Signed lateral error, m, positive left of the path's forward direction.
    pub lateral_error_m: f64,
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
    /// The controller's status word (`ok`, `end`, `invalid`).
    pub status: &'static str,
    /// The desired point was reset to the nearest path point (4.3.3).
    pub reset: bool,
}

/// The CSV header (the first 14 columns are the stable interface).
pub const TRACE_HEADER: &str = "t_s,x_m,y_m,heading_rad,v_mps,omega_radps,s_d_m,lateral_error_m,lambda,fx,fy,mode,singular,saturated,limited,delta_theta_rad,curvature_per_m,status,reset";

/// A whole trace.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    /// The rows in time order.
    pub rows: Vec<TraceRow>,
}

impl Trace {
    /// The CSV text: header, then one line per row. Numbers use Rust's
    /// shortest round-trip form, so equal runs give equal bytes.
    pub fn to_csv(&self) -> String {
        let mut out = String::with_capacity(self.rows.len() * 160 + 200);
        out.push_str(TRACE_HEADER);
        out.push('\n');
        for r in &self.rows {
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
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
                r.status,
                u8::from(r.reset)
            );
        }
        out
    }
}
