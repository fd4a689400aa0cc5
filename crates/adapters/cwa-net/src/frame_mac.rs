//! The key that binds a link session's frames to its handshake
//! (protocol version 3, `docs/PROTOCOL.md`).
//!
//! Once both sides have proved that they know the run's token over two
//! fresh nonces, each derives the same session key from the token and
//! those nonces ([`crate::Token::session_key`]); every later frame, both
//! ways, carries a tag over its direction, its sequence number and its
//! bytes. A relay that passed the handshake through knows neither the
//! token nor the key: it can drop or delay frames, never change one, make
//! one up, or play one again.
//!
//! - the key: `K = HMAC-SHA256(token, "cwa link v3 session\n" + client
//!   nonce + "\n" + server nonce)` (32 bytes);
//! - a frame's tag: `HMAC-SHA256(K, "cwa link v3 " + DIR + "\n" + N +
//!   "\n" + payload)`, 64 hex digits, `DIR` being `to-server` or
//!   `to-client` and `N` the frame's sequence number in decimal.

use crate::token::hex;

/// Which way a frame travels; each direction has its own label in the
/// tag, so that a frame cannot be reflected back to its sender.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// From the client (a joystick, the page) to `cwa serve`.
    ToServer,
    /// From `cwa serve` to the client.
    ToClient,
}

impl Direction {
    /// The label in the tag: `to-server` or `to-client`.
    pub fn label(self) -> &'static str {
        match self {
            Direction::ToServer => "to-server",
            Direction::ToClient => "to-client",
        }
    }
}

/// A link session's key (its `Debug` form hides it).
#[derive(Clone)]
pub struct SessionKey(ring::hmac::Key);

impl std::fmt::Debug for SessionKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("SessionKey(<hidden>)")
    }
}

/// The length of a tag, hex digits.
pub const TAG_HEX: usize = 64;

/// `n` in decimal, written into `buf` (no allocation on the link's path).
fn decimal(mut n: u64, buf: &mut [u8; 20]) -> &[u8] {
    let mut i = buf.len();
    loop {
        i -= 1;
        buf[i] = b'0' + (n % 10) as u8;
        n /= 10;
        if n == 0 {
            return &buf[i..];
        }
    }
}

impl SessionKey {
    /// The key whose 32 bytes are `raw` (the derivation is
    /// [`crate::Token::session_key`]).
    pub(crate) fn from_bytes(raw: &[u8]) -> Self {
        Self(ring::hmac::Key::new(ring::hmac::HMAC_SHA256, raw))
    }

    fn sign(&self, dir: Direction, n: u64, payload: &[u8]) -> ring::hmac::Tag {
        let mut ctx = ring::hmac::Context::with_key(&self.0);
        ctx.update(b"cwa link v3 ");
        ctx.update(dir.label().as_bytes());
        ctx.update(b"\n");
        let mut digits = [0u8; 20];
        ctx.update(decimal(n, &mut digits));
        ctx.update(b"\n");
        ctx.update(payload);
        ctx.sign()
    }

    /// The tag of frame `n` going `dir` with `payload`, as
    /// [`TAG_HEX`] lowercase hex digits.
    pub fn tag(&self, dir: Direction, n: u64, payload: &[u8]) -> String {
        hex(self.sign(dir, n, payload).as_ref())
    }

    /// Whether `tag` (lowercase hex, as [`SessionKey::tag`] writes it) is the tag of frame `n` going
    /// `dir` with `payload`, compared in constant time.
    pub fn verify(&self, dir: Direction, n: u64, payload: &[u8], tag: &[u8]) -> bool {
        use subtle::ConstantTimeEq;
        if tag.len() != TAG_HEX {
            return false;
        }
        // Written as `tag` writes it, into a buffer on the stack: no
        // allocation on the link's path.
        const DIGITS: &[u8; 16] = b"0123456789abcdef";
        let mut want = [0u8; TAG_HEX];
        for (i, b) in self.sign(dir, n, payload).as_ref().iter().enumerate() {
            want[2 * i] = DIGITS[usize::from(b >> 4)];
            want[2 * i + 1] = DIGITS[usize::from(b & 15)];
        }
        bool::from(want.ct_eq(tag))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Token;

    #[test]
    fn a_tag_binds_the_key_the_direction_the_number_and_the_bytes() {
        let t = Token::parse(&"t".repeat(40), "t").unwrap();
        let k = t.session_key("c1", "s1");
        let tag = k.tag(Direction::ToServer, 7, b"{\"type\":\"bye\"}");
        assert_eq!(tag.len(), TAG_HEX);
        let ok = |k: &SessionKey, d, n, p: &[u8]| k.verify(d, n, p, tag.as_bytes());
        assert!(ok(&k, Direction::ToServer, 7, b"{\"type\":\"bye\"}"));
        assert!(!k.verify(
            Direction::ToServer,
            7,
            b"{\"type\":\"bye\"}",
            tag.to_uppercase().as_bytes()
        ));
        assert!(!ok(&k, Direction::ToClient, 7, b"{\"type\":\"bye\"}"));
        assert!(!ok(&k, Direction::ToServer, 8, b"{\"type\":\"bye\"}"));
        assert!(!ok(&k, Direction::ToServer, 7, b"{\"type\":\"byf\"}"));
        // Other nonces, another token: another key.
        assert!(!ok(
            &t.session_key("c1", "s2"),
            Direction::ToServer,
            7,
            b"{\"type\":\"bye\"}"
        ));
        let u = Token::parse(&"u".repeat(40), "t").unwrap();
        assert!(!ok(
            &u.session_key("c1", "s1"),
            Direction::ToServer,
            7,
            b"{\"type\":\"bye\"}"
        ));
        assert!(!k.verify(Direction::ToServer, 7, b"{}", b"00"));
    }

    #[test]
    fn numbers_are_written_as_decimal() {
        let mut b = [0u8; 20];
        for n in [0, 7, 10, 12, 999, 1_000_001, u64::MAX] {
            assert_eq!(decimal(n, &mut b), n.to_string().as_bytes());
        }
    }

    #[test]
    fn the_key_and_tag_are_the_documented_hmacs() {
        // Computed here with ring's HMAC directly, from the formulas in
        // the module's docs (and docs/PROTOCOL.md).
        let token = "t".repeat(40);
        let t = Token::parse(&token, "t").unwrap();
        let outer = ring::hmac::Key::new(ring::hmac::HMAC_SHA256, token.as_bytes());
        let raw = ring::hmac::sign(&outer, b"cwa link v3 session\nc1\ns1");
        let k = ring::hmac::Key::new(ring::hmac::HMAC_SHA256, raw.as_ref());
        let want = hex(ring::hmac::sign(&k, b"cwa link v3 to-client\n12\n{\"x\":1}").as_ref());
        assert_eq!(
            t.session_key("c1", "s1")
                .tag(Direction::ToClient, 12, b"{\"x\":1}"),
            want
        );
    }
}
