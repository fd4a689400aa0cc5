//! Chair kinematics and the Elastic Path Controller (EPC) of the
//! Collaborative Wheelchair Assistant.
//!
//! Pure computation: a controller takes the chair's state and the stick
//! reading and returns a command ([`Controller::step`]); the caller's loop
//! (simulator or real-time runtime) only carries data to it and hands it
//! `dt_s`. No I/O, no clock.
//!
//! | thesis | here |
//! |---|---|
//! | Free / Constrained / Elastic Mode (3.3), Auto Mode (3.2.3) | [`Mode`], [`Controller`] |
//! | velocity ratio `K` (3.1–3.2) | [`ChairGeometry::velocity_ratio`] |
//! | `l`, `l'`, `M`, `b`, `U = M⁻¹(u − b)` (3.10–3.17) | [`epc::evaluate`], [`epc::control_matrix`] |
//! | EPC law (3.20), normal force (3.21) | [`epc::evaluate`] |
//! | dead band (3.22), elastic coefficient λ (3.23), `l_max` (3.24) | [`dead_band`], [`elastic_coefficient`], [`EpcParams::l_max_m`] |
//! | singular region, Fig. 3.22 (3.6.5, 3.29–3.30) | [`singularity`], [`held_push`] |
//! | Samson's controller (3.3–3.9), Brent's original (3.5.2) | [`samson`], [`Law::Brent`] |
//! | nonlinear EPC (4.9–4.12), nearest-point reset (4.3.3) | [`epc::nonlinear_restoring`], [`DesiredPointParams::reset_angle_rad`] |
//! | parameter sets (thesis note 14), H2 gains (4.2) | [`presets`] |
//!
//! ## Readings taken (numbered notes of docs/THESIS-NOTES.md)
//! * Derivatives are with respect to the distance travelled, `ds = |v| dt`;
//!   the law works in the travel frame, so backing (Fig. 3.27) is stable
//!   with the heading kept (thesis note 7).
//! * The desired point is either the perpendicular projection of the chair
//!   on the path, tracked locally (the `chair` preset), or integrated from
//!   `s_d'' = TᵀU` (eq. 3.13, the thesis presets); each preset pairs it with
//!   the bias of eq. 3.15 exact for it ([`BiasForm`], thesis note 9).
//! * Singular region (thesis note 10): the four cases of Fig. 3.22
//!   ([`singularity::singular_motion`]) inside, and an exit guard outside
//!   ([`SingularRegion::guard`], [`epc::exit_guard_bounds`]) so the law
//!   cannot steer straight back in. A sideways push that chose the case
//!   with `F_x = 0` is the figure's `F_i`, held in the world: in ② and ④ the
//!   chair turns on until aligned to `−F_i`, then follows it
//!   ([`held_push`], thesis note 22).
//! * A push to the user's left moves the chair to the user's left, forward
//!   or backward, and `‖F⊥‖ = β|F_y|` when aligned (thesis note 8).
//!
//! ## Physical limits, beyond the thesis
//! The thesis's law asks for curvatures no chair can turn. Here the turn
//! rate is always saturated at `ω_max` (and reported), and the `chair`
//! preset adds two bounds on the normal part of `u`: a lateral-demand bound
//! `|u_n| ≤ 0.8 /m` and an approach-angle barrier that keeps the travel
//! direction within 45° of the path, so the controller never steers the
//! chair into the singular region by itself. Both are inactive in steady
//! state, so `l_ss = β|F_y|/P` (eq. 3.26) holds. The `chair` preset also
//! evaluates the bias `b` for the projected desired point
//! ([`BiasForm::Projection`]), which makes that law exact on arcs.
// The maths floor: no unsafe code, and no I/O, clock or thread
// (`clippy.toml`'s disallowed methods; ARCHITECTURE.md).
#![forbid(unsafe_code)]

mod chair;
mod controller;
pub mod elastic;
pub mod epc;
mod error;
pub mod held_push;
mod law;
mod mode;
mod params;
pub mod presets;
pub mod samson;
mod serde_units;
pub mod singularity;
mod state;
pub mod tuning;

pub use chair::{ChairGeometry, ChairLimits, WheelSpeeds};
pub use controller::{wrap_angle, Controller, MAX_POSE_M};
pub use elastic::{dead_band, elastic_coefficient};
pub use error::ParamError;
pub use law::{BiasForm, DesiredPoint, Law};
pub use mode::Mode;
pub use params::{
    Bounds, DesiredPointParams, Elastic, EpcParams, Gains, Nonlinear, SingularRegion, StickScale,
};
pub use presets::{preset, Preset, PRESET_NAMES};
pub use singularity::SingularCase;
pub use state::{Command, InvalidInput, Pose2, Status, StepReport, StickInput};
