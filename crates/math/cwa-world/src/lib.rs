//! The world round the chair (thesis sections 5.3.2, 5.4, 5.5; thesis notes 1, 12, 13).
//!
//! Pure geometry and force laws, no I/O and no clock (the sensor ring's
//! randomness comes from a seeded generator handed in):
//!
//! * [`World`]: obstacles (circles, rotated rectangles, convex polygons) and
//!   named lines, with parry2d doing the geometry;
//! * [`Footprint`]: the chair's rectangle about the vehicle centre point
//!   (VCP): collision and clearance, and the front border's distance to a
//!   target line (section 5.5.2);
//! * [`UltrasonicRing`]: 24 sensors 15° apart round the VCP (Fig. 5.9);
//! * [`in_danger`]: the security region of radius `r_s` (Fig. 5.10);
//! * [`ForceCurve`], [`ForceCurveParams`]: the linear (eqs. 5.1–5.2),
//!   hyperbola (5.4) and hybrid (5.5–5.7, as corrected in thesis note 1) curves;
//! * [`feedback`]: `F_FB = F_pe + F_ob` saturated at `F_max` (thesis note 13) and the
//!   force-feedback joystick's ±1000 units (thesis note 12), mapped to the
//!   controller's full stick ([`feedback::stick_from_device`]).
//!
//! Frames: world (REP 103) and chair (x forward, y left).
// The maths floor: no unsafe code, and no I/O, clock or thread
// (`clippy.toml`'s disallowed methods; ARCHITECTURE.md).
#![forbid(unsafe_code)]

mod broad_phase;
mod error;
pub mod feedback;
mod footprint;
mod obstacle;
mod obstacle_force;
mod security_region;
mod sensors;
mod world;

pub use error::WorldError;
pub use footprint::Footprint;
pub use obstacle::{LineSpec, ObstacleSpec};
pub use obstacle_force::{obstacle_force_in_chair, ForceCurve, ForceCurveParams, HybridDerived};
pub use security_region::in_danger;
pub use sensors::{nearest_echo, Echo, RingParams, UltrasonicRing};
pub use world::{Clearance, World, CONTACT_TOLERANCE_M};
