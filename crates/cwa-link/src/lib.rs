//! The link between the controller computer and the joystick computer
//! (section 5.3.3, Figs. 5.2–5.7), as specified in `docs/PROTOCOL.md`.
//!
//! Newline-delimited JSON over TCP (`TCP_NODELAY` on both ends): a version
//! handshake, then stick frames from the client at 50 Hz or more, each
//! answered by the feedback force and a short state. The messages
//! ([`protocol`]), a bounded line framer ([`framing`]) and the validation
//! of every frame are pure; [`server`] (one driver at a time, feeding the
//! live loop's lock-free input slot) and [`client`] (the joystick side) run on
//! tokio; [`input`] holds the joystick's back ends (evdev force-feedback
//! joystick, terminal keyboard, script).
#![warn(missing_docs)]

pub mod client;
pub mod framing;
pub mod input;
pub mod protocol;
pub mod server;

pub use framing::{Framer, FramingError};
pub use protocol::{
    decode_client, decode_server, encode, ClientMsg, LinkError, Role, ServerMsg, MAX_FRAME_BYTES,
    PROTOCOL_VERSION,
};
