//! What one cycle reports.

use cwa_control::StepReport;
use serde::{Deserialize, Serialize};

/// The result of one cycle: the controller's report (command, wheel speeds,
/// what it saw) and what the cycle added: the obstacle force, the security
/// region and the feedback force for the joystick. `Copy`, serde: for the
/// link, recording and replay.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CycleReport {
    /// The controller's step.
    pub step: StepReport,
    /// Distance from the VCP to the nearest echo, m (`None`: no echo).
    pub nearest_echo_m: Option<f64>,
    /// In danger: an echo inside the security region `r_s` (Fig. 5.10).
    pub danger: bool,
    /// Obstacle force `F_ob` in the chair frame (section 5.4.1), `[x, y]`.
    pub f_ob_in_chair: [f64; 2],
    /// Path-error force `F_pe` in the chair frame (thesis note 13), `[x, y]`.
    pub f_pe_in_chair: [f64; 2],
    /// Feedback force `F_FB = F_pe + F_ob`, saturated at `F_max`, chair
    /// frame (thesis note 13): felt on the stick, never fed to the chair.
    pub f_fb_in_chair: [f64; 2],
}
