//! The link between the controller computer and the joystick computer
//! (section 5.3.3, Figs. 5.2–5.7), as specified in `docs/PROTOCOL.md`.
//!
//! Newline-delimited JSON over TCP (`TCP_NODELAY` and keepalive on both
//! ends; TLS with a pinned certificate for remote clients): a handshake
//! in which both ends prove the run's token, then stick frames from the
//! client at 50 Hz or more, each answered by the feedback force and a
//! short state, every one of them sealed to the session ([`seal`]: a tag
//! over its direction, number and bytes). The messages ([`protocol`]), a
//! bounded line framer ([`framing`]), the seal, and each client's
//! [`session`] (token, one driver at a time, the seat released when the
//! driver's input is no longer fresh, [`duty`]) are pure but for
//! the loop's lock-free slots; [`server`] (admission caps and deadlines)
//! and [`client`] (the joystick side) run on tokio; [`input`] holds the
//! joystick's back ends (evdev force-feedback joystick, terminal keyboard,
//! script).
// Unsafe code, only for the keyboard back end's raw terminal
// (`input::terminal`: isatty, tcgetattr, tcsetattr on standard input).
// Each block says why it is sound (`// SAFETY:`).
#![allow(unsafe_code)]

pub mod client;
pub mod duty;
pub mod framing;
pub mod handshake;
pub mod input;
pub mod protocol;
pub mod seal;
pub mod server;
pub mod session;

pub use framing::{Framer, FramingError};
pub use protocol::{
    decode_client, decode_server, encode, encode_json, ClientMsg, LinkError, Role, ServerMsg,
    MAX_FRAME_BYTES, PROTOCOL_VERSION,
};
pub use seal::{Channel, Opener, SealError, Sealer};
