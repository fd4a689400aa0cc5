//! Sealed frames (protocol version 3, `docs/PROTOCOL.md`): after the
//! handshake every frame, both ways, is `N TAG JSON`: its sequence number
//! `N` (decimal, from 1, strictly increasing in each direction), a space,
//! its tag (64 hex digits, [`cwa_net::frame_mac`]: over the direction, `N`
//! and the JSON's bytes with the session's key), a space, and the message
//! as before. A frame whose tag does not check out, or whose number does
//! not increase, is refused: a relay in the middle can drop or delay
//! frames (the stale stop handles that), never change, make up or replay
//! one.

use cwa_net::{Direction, SessionKey, Token};
use thiserror::Error;

/// Why a sealed frame was refused.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum SealError {
    /// Not of the form `N TAG JSON`.
    #[error("frame not sealed (protocol version 3 seals every frame after the handshake as `N TAG JSON`)")]
    Unsealed,
    /// The tag does not check out: the frame was changed on its way, or
    /// made by someone without the session's key.
    #[error("frame {n} failed its check: it was changed on its way or made without the session's key (a relay between the two ends?)")]
    BadTag {
        /// The frame's number as it came.
        n: u64,
    },
    /// The number did not increase: a frame played again, or out of order.
    #[error("frame {n} came after frame {last}: a frame played again or out of order")]
    Replayed {
        /// The frame's number.
        n: u64,
        /// The last number accepted.
        last: u64,
    },
}

/// Seals the frames one end sends.
#[derive(Debug, Clone)]
pub struct Sealer {
    key: SessionKey,
    dir: Direction,
    next: u64,
}

impl Sealer {
    /// The frame `N TAG JSON` of the message `json` (one line of JSON,
    /// without its newline), numbered one more than the last.
    pub fn seal(&mut self, json: &str) -> String {
        self.next += 1;
        let n = self.next;
        let tag = self.key.tag(self.dir, n, json.as_bytes());
        format!("{n} {tag} {json}")
    }
}

/// Checks the frames one end receives.
#[derive(Debug, Clone)]
pub struct Opener {
    key: SessionKey,
    dir: Direction,
    last: u64,
}

impl Opener {
    /// The JSON of the sealed frame `frame` (without its newline), once its
    /// tag has checked out and its number is above the last one accepted.
    pub fn open<'a>(&mut self, frame: &'a [u8]) -> Result<&'a [u8], SealError> {
        let (n_text, rest) = split_space(frame).ok_or(SealError::Unsealed)?;
        let (tag, json) = split_space(rest).ok_or(SealError::Unsealed)?;
        let n = std::str::from_utf8(n_text)
            .ok()
            .filter(|t| !t.is_empty() && t.len() <= 20 && t.bytes().all(|b| b.is_ascii_digit()))
            .and_then(|t| t.parse::<u64>().ok())
            .ok_or(SealError::Unsealed)?;
        if !self.key.verify(self.dir, n, json, tag) {
            return Err(SealError::BadTag { n });
        }
        if n <= self.last {
            return Err(SealError::Replayed { n, last: self.last });
        }
        self.last = n;
        Ok(json)
    }
}

fn split_space(b: &[u8]) -> Option<(&[u8], &[u8])> {
    let i = b.iter().position(|&c| c == b' ')?;
    Some((&b[..i], &b[i + 1..]))
}

/// One end's two halves of a session: what it sends, sealed, and what it
/// receives, checked.
#[derive(Debug, Clone)]
pub struct Channel {
    /// Seals what this end sends.
    pub sealer: Sealer,
    /// Checks what this end receives.
    pub opener: Opener,
}

impl Channel {
    fn new(key: SessionKey, send: Direction, recv: Direction) -> Self {
        Self {
            sealer: Sealer {
                key: key.clone(),
                dir: send,
                next: 0,
            },
            opener: Opener {
                key,
                dir: recv,
                last: 0,
            },
        }
    }

    /// The server's end of the session whose handshake used these nonces.
    pub fn server(token: &Token, client_nonce: &str, server_nonce: &str) -> Self {
        let key = token.session_key(client_nonce, server_nonce);
        Self::new(key, Direction::ToClient, Direction::ToServer)
    }

    /// The client's end of the session whose handshake used these nonces.
    pub fn client(token: &Token, client_nonce: &str, server_nonce: &str) -> Self {
        let key = token.session_key(client_nonce, server_nonce);
        Self::new(key, Direction::ToServer, Direction::ToClient)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn pair() -> (Channel, Channel) {
        let t = Token::parse(&"k".repeat(40), "test").unwrap();
        (Channel::client(&t, "c", "s"), Channel::server(&t, "c", "s"))
    }

    #[test]
    fn a_sealed_frame_opens_once_at_the_other_end_only() {
        let (mut c, mut s) = pair();
        let f = c.sealer.seal(r#"{"type":"stick","seq":0,"fx":0,"fy":0}"#);
        assert!(f.starts_with("1 "), "{f}");
        // Not at the sender's own end (a reflected frame).
        assert_eq!(
            c.clone().opener.open(f.as_bytes()),
            Err(SealError::BadTag { n: 1 })
        );
        assert_eq!(
            s.opener.open(f.as_bytes()).unwrap(),
            br#"{"type":"stick","seq":0,"fx":0,"fy":0}"#
        );
        // Played again: refused.
        assert_eq!(
            s.opener.open(f.as_bytes()),
            Err(SealError::Replayed { n: 1, last: 1 })
        );
        // A dropped frame is no error; going back is.
        let _lost = c.sealer.seal("{}");
        let third = c.sealer.seal("{}");
        assert!(s.opener.open(third.as_bytes()).is_ok());
        // Unsealed, or a number that is not one.
        for bad in ["{\"type\":\"bye\"}", "x 00 {}", "-1 00 {}", "1 {}"] {
            assert!(s.opener.open(bad.as_bytes()).is_err(), "{bad}");
        }
        // The other way.
        let back = s.sealer.seal(r#"{"type":"error","reason":"x"}"#);
        assert!(c.opener.open(back.as_bytes()).is_ok());
    }

    proptest! {
        /// Whatever a relay changes in a sealed frame (one byte anywhere,
        /// to anything else), the frame is refused.
        #[test]
        fn any_changed_byte_is_refused(at in 0usize..200, to in any::<u8>()) {
            let (mut c, mut s) = pair();
            let f = c.sealer.seal(r#"{"type":"stick","seq":41,"fx":0.0,"fy":-0.0}"#);
            let mut b = f.into_bytes();
            let i = at % b.len();
            prop_assume!(b[i] != to);
            b[i] = to;
            prop_assert!(s.opener.open(&b).is_err());
        }
    }
}
