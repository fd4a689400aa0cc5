//! What the CWA's servers trust, and how they keep a flood from the
//! driver: shared by the link server (`cwa-link`), the web server
//! (`cwa-web`) and the joystick client.
//!
//! - [`token`]: the run's secret, made fresh or read from a private file,
//!   compared in constant time;
//! - [`bind`]: the loopback rule (nothing listens beyond loopback unless
//!   `--remote`, which turns TLS on);
//! - [`tls`]: the server's certificate (PEM files, or self-signed and kept
//!   so its fingerprint stays the same) and the client that trusts one
//!   pinned certificate;
//! - [`host`]: the same-host and same-origin rule against DNS rebinding and
//!   foreign pages;
//! - [`frame_mac`]: the session key that binds a link session's frames
//!   to its handshake, and each frame's tag;
//! - [`gate`]: admission caps that evict silent strangers first;
//! - [`limits`]: open-file limits, accept back-off, TCP keepalive;
//! - [`stream`]: plain and TLS connections as one stream type;
//! - [`accept`]: taking connections with back-off, and refusing them at
//!   once with a last word that reaches the client;
//! - [`listen`](mod@listen): both loopbacks held on a port, with a listen queue
//!   sized for a flood;
//! - [`sources`]: per-source caps and rates of TLS handshakes;
//! - [`intake`]: accepting, shedding and handshaking on a thread of its
//!   own, away from the driver's runtime ([`movable`]: a stream moved
//!   between runtimes).
//!
//! The threat model is in `docs/SECURITY.md`.
// Unsafe code, only for system calls libc offers no safe form of: the
// open-file limit and a thread's nice value (`limits`: getrlimit,
// setrlimit, setpriority) and the effective user that must own the token
// and TLS files (`token`, `tls`: geteuid). Each block says why it is
// sound (`// SAFETY:`).
#![allow(unsafe_code)]

pub mod accept;
pub mod bind;
pub mod frame_mac;
pub mod gate;
pub mod host;
pub mod intake;
pub mod limits;
pub mod listen;
pub mod movable;
mod pem_files;
pub mod sources;
pub mod stream;
pub mod tls;
pub mod token;

pub use accept::{next_connection, refuse};
pub use bind::{resolve_all, resolve_bind};
pub use frame_mac::{Direction, SessionKey};
pub use gate::{Cap, CapGuard, Full, Gate, Pass, Ticket};
pub use host::HostRule;
pub use intake::{Arrival, Intake, IntakeRules};
pub use limits::{raise_nofile_limit, tune_stream, AcceptBackoff};
pub use listen::{listen, BACKLOG};
pub use movable::MovableTcp;
pub use sources::{SourceRules, Sources};
pub use stream::{connect, Acceptor, ClientConn, Conn, Detached, ServerConn};
pub use tls::{pinned_client_config, server_name, ClientTls, Fingerprint, TlsIdentity};
pub use token::{nonce, Side, Token};

use thiserror::Error;

/// Why a trust setting was refused.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum NetError {
    /// A token that is too short or holds other characters.
    #[error("{0}")]
    BadToken(String),
    /// A secret's file that others may read, or not ours.
    #[error("{0}")]
    NotPrivate(String),
    /// A bind address refused by the loopback rule, or unresolvable.
    #[error("{0}")]
    Bind(String),
    /// A certificate, key or TLS setting.
    #[error("TLS: {0}")]
    Tls(String),
    /// A pin that is not `sha256:` and 64 hex digits.
    #[error("--pin {0}")]
    BadPin(String),
    /// A file could not be read or written.
    #[error("{0}")]
    Io(String),
    /// The operating system's random generator failed.
    #[error("the operating system's random generator failed")]
    Random,
}
