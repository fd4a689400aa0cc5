//! The run's secret: a random token every client must show.
//!
//! A fresh token has 256 bits from the operating system's generator,
//! written as 64 lowercase hex digits (URL-safe). A token read from a file
//! (`--token-file`) must be at least 32 characters of `A–Z a–z 0–9 - _ . ~`
//! (at least 128 bits as hex, more as base64url), in a file that only its
//! owner can read or write (mode 0600 or stricter). Tokens are compared in
//! constant time.
//!
//! Over the link the token itself never travels: each side proves that it
//! knows it with an HMAC-SHA256 over two fresh nonces ([`Token::proof`]),
//! the server first, so that a program squatting the server's port learns
//! nothing from a joystick that connects to it.

use crate::NetError;
use cwa_folder::{Folder, FolderError};
use std::os::unix::fs::MetadataExt;
use std::path::Path;
use subtle::ConstantTimeEq;

/// The fewest characters a token may have (128 bits as hex digits).
pub const MIN_TOKEN_CHARS: usize = 32;

/// The most characters a token may have.
pub const MAX_TOKEN_CHARS: usize = 256;

/// A run's secret. Its `Debug` form hides the value.
#[derive(Clone, PartialEq, Eq)]
pub struct Token(String);

impl std::fmt::Debug for Token {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Token(<{} characters>)", self.0.len())
    }
}

impl Token {
    /// A fresh token: 32 random bytes from the operating system, as 64
    /// lowercase hex digits.
    pub fn generate() -> Result<Self, NetError> {
        use ring::rand::SecureRandom;
        let mut bytes = [0u8; 32];
        ring::rand::SystemRandom::new()
            .fill(&mut bytes)
            .map_err(|_| NetError::Random)?;
        Ok(Self(hex(&bytes)))
    }

    /// Checks `text` as a token: 32 to 256 URL-safe characters
    /// (`A–Z a–z 0–9 - _ . ~`); `what` names where it came from.
    pub fn parse(text: &str, what: &str) -> Result<Self, NetError> {
        let t = text.trim();
        let n = t.chars().count();
        if !(MIN_TOKEN_CHARS..=MAX_TOKEN_CHARS).contains(&n) {
            return Err(NetError::BadToken(format!(
                "{what}: a token has {MIN_TOKEN_CHARS} to {MAX_TOKEN_CHARS} characters, this one {n}"
            )));
        }
        if let Some(c) = t
            .chars()
            .find(|c| !(c.is_ascii_alphanumeric() || "-_.~".contains(*c)))
        {
            return Err(NetError::BadToken(format!(
                "{what}: a token holds only A-Z a-z 0-9 - _ . ~ (found {c:?})"
            )));
        }
        Ok(Self(t.to_string()))
    }

    /// Reads the token of `file`, refusing a file that its group or
    /// others may read or write (mode 0600 or stricter is required), a
    /// symbolic link, a file with more than one name (a hard link), or a
    /// file that is not the current user's. The file is opened once, by
    /// its folder's descriptor, and checked and read through that one
    /// descriptor.
    pub fn read_file(file: &Path) -> Result<Self, NetError> {
        let (folder, name) = token_folder(file)?;
        Self::read_in(&folder, &name, file)
    }

    /// The token of `name` in `folder` (`file` as the person gave it, for
    /// messages), as [`Token::read_file`] reads it.
    fn read_in(folder: &Folder, name: &str, file: &Path) -> Result<Self, NetError> {
        let what = file.display().to_string();
        let (f, meta) = folder
            .open_file(name)
            .map_err(folder_error)?
            .ok_or_else(|| NetError::Io(format!("{what}: no such file")))?;
        check_private(&meta, &what)?;
        let mut text = String::new();
        use std::io::Read;
        f.take(MAX_TOKEN_CHARS as u64 + 2)
            .read_to_string(&mut text)
            .map_err(|e| NetError::Io(format!("{what}: {e}")))?;
        Self::parse(&text, &what)
    }

    /// The token of `file`; when there is no such file, a fresh token is
    /// written to it first (atomically, with mode 0600, never over an
    /// existing file), so that a joystick on the same machine can read it.
    /// The file is read as [`Token::read_file`] reads it.
    pub fn read_or_create(file: &Path) -> Result<(Self, bool), NetError> {
        let (folder, name) = token_folder(file)?;
        match folder.entry(&name).map_err(folder_error)? {
            Some(_) => Ok((Self::read_in(&folder, &name, file)?, false)),
            None => {
                let t = Self::generate()?;
                match folder.write_new(&name, format!("{}\n", t.0).as_bytes(), 0o600) {
                    Ok(()) => Ok((t, true)),
                    // Made meanwhile by someone else: read it as any file.
                    Err(FolderError::Exists { .. }) => {
                        Ok((Self::read_in(&folder, &name, file)?, false))
                    }
                    Err(e) => Err(folder_error(e)),
                }
            }
        }
    }

    /// The token's text (to print in the page's address, once).
    pub fn expose(&self) -> &str {
        &self.0
    }

    /// Whether `candidate` is this token, in time independent of where
    /// the two differ (a different length is refused at once: the length
    /// is no secret).
    pub fn matches(&self, candidate: &str) -> bool {
        let (a, b) = (self.0.as_bytes(), candidate.as_bytes());
        a.len() == b.len() && bool::from(a.ct_eq(b))
    }

    fn tag_message(side: Side, first: &str, second: &str) -> String {
        let label = match side {
            Side::Server => "server",
            Side::Client => "client",
        };
        format!("cwa link v3 {label}\n{first}\n{second}")
    }

    /// The key of the link session whose handshake used `client_nonce` and
    /// `server_nonce`: `HMAC-SHA256(token, "cwa link v3 session\n" +
    /// client nonce + "\n" + server nonce)`. Every frame after the
    /// handshake carries a tag made with it ([`crate::frame_mac`]).
    pub fn session_key(&self, client_nonce: &str, server_nonce: &str) -> crate::SessionKey {
        let key = ring::hmac::Key::new(ring::hmac::HMAC_SHA256, self.0.as_bytes());
        let msg = format!("cwa link v3 session\n{client_nonce}\n{server_nonce}");
        crate::SessionKey::from_bytes(ring::hmac::sign(&key, msg.as_bytes()).as_ref())
    }

    /// The proof that `side` knows the token:
    /// `HMAC-SHA256(token, "cwa link v3 SIDE\nFIRST\nSECOND")` as 64 hex
    /// digits. The server proves over (the client's nonce, its own); the
    /// client over (the server's nonce, its own). The labels keep one
    /// side's proof from serving as the other's.
    pub fn proof(&self, side: Side, first: &str, second: &str) -> String {
        let key = ring::hmac::Key::new(ring::hmac::HMAC_SHA256, self.0.as_bytes());
        hex(ring::hmac::sign(&key, Self::tag_message(side, first, second).as_bytes()).as_ref())
    }

    /// Whether `proof` (hex) is `side`'s proof over `first` and `second`,
    /// checked in constant time.
    pub fn check_proof(&self, side: Side, first: &str, second: &str, proof: &str) -> bool {
        let Some(tag) = unhex(proof) else {
            return false;
        };
        let key = ring::hmac::Key::new(ring::hmac::HMAC_SHA256, self.0.as_bytes());
        ring::hmac::verify(
            &key,
            Self::tag_message(side, first, second).as_bytes(),
            &tag,
        )
        .is_ok()
    }
}

/// Which end of the link proves it knows the token.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// `cwa serve` (proves first).
    Server,
    /// The joystick.
    Client,
}

/// A fresh nonce: 16 random bytes as 32 hex digits.
pub fn nonce() -> Result<String, NetError> {
    use ring::rand::SecureRandom;
    let mut bytes = [0u8; 16];
    ring::rand::SystemRandom::new()
        .fill(&mut bytes)
        .map_err(|_| NetError::Random)?;
    Ok(hex(&bytes))
}

/// Whether `s` is a nonce as [`nonce`] makes them (16 to 64 hex digits).
pub fn is_nonce(s: &str) -> bool {
    (32..=128).contains(&s.len()) && s.len() % 2 == 0 && s.bytes().all(|b| b.is_ascii_hexdigit())
}

fn unhex(s: &str) -> Option<Vec<u8>> {
    if s.len() % 2 != 0 || s.len() > 256 {
        return None;
    }
    (0..s.len() / 2)
        .map(|i| u8::from_str_radix(s.get(2 * i..2 * i + 2)?, 16).ok())
        .collect()
}

/// The folder holding the token's `file`, opened, and the file's name in
/// it.
fn token_folder(file: &Path) -> Result<(Folder, String), NetError> {
    let parent = match file.parent().filter(|p| !p.as_os_str().is_empty()) {
        Some(p) => p.display().to_string(),
        None => "the current folder".to_string(),
    };
    Folder::parent_of(file, &parent, false).map_err(folder_error)
}

/// A folder's refusal as a trust error: a link of either kind, or a file
/// that is not a regular one, is no place for a secret.
pub(crate) fn folder_error(e: FolderError) -> NetError {
    match e {
        FolderError::Io { .. } | FolderError::NotFound { .. } => NetError::Io(e.to_string()),
        _ => NetError::NotPrivate(e.to_string()),
    }
}

/// Refuses a file that is not the current user's, or that its group or
/// others may read or write.
pub(crate) fn check_private(meta: &std::fs::Metadata, what: &str) -> Result<(), NetError> {
    let mode = meta.mode() & 0o777;
    if mode & 0o077 != 0 {
        return Err(NetError::NotPrivate(format!(
            "{what}: mode {mode:04o} lets others read it; make it 0600 (chmod 600 {what})"
        )));
    }
    // SAFETY: geteuid has no preconditions.
    let me = unsafe { libc::geteuid() };
    if meta.uid() != me {
        return Err(NetError::NotPrivate(format!(
            "{what}: owned by user {}, not by this process's user {me}",
            meta.uid()
        )));
    }
    Ok(())
}

/// Lowercase hex digits of `bytes`.
pub fn hex(bytes: &[u8]) -> String {
    const DIGITS: &[u8; 16] = b"0123456789abcdef";
    let mut s = String::with_capacity(bytes.len() * 2);
    for b in bytes {
        s.push(DIGITS[usize::from(b >> 4)] as char);
        s.push(DIGITS[usize::from(b & 15)] as char);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    /// A fresh folder for `name` (removed when its guard drops, so a
    /// failing test leaks nothing) and the path the test uses.
    fn temp(name: &str) -> (tempfile::TempDir, std::path::PathBuf) {
        let d = tempfile::Builder::new()
            .prefix(&format!("cwa-net-token-{name}-"))
            .tempdir()
            .unwrap();
        let p = d.path().to_path_buf();
        (d, p)
    }

    #[test]
    fn fresh_tokens_are_long_url_safe_and_different() {
        let a = Token::generate().unwrap();
        let b = Token::generate().unwrap();
        assert_eq!(a.expose().len(), 64);
        assert!(a.expose().chars().all(|c| c.is_ascii_hexdigit()));
        assert_ne!(a, b);
        assert!(a.matches(a.expose()));
        assert!(!a.matches(b.expose()));
        assert!(!a.matches(""));
        assert!(!a.matches(&a.expose()[..63]));
        assert!(!format!("{a:?}").contains(a.expose()), "Debug hides it");
    }

    #[test]
    fn proofs_show_the_token_without_giving_it() {
        let t = Token::parse(&"t".repeat(40), "t").unwrap();
        let other = Token::parse(&"u".repeat(40), "t").unwrap();
        let (c, s) = (nonce().unwrap(), nonce().unwrap());
        assert!(is_nonce(&c) && c != s);
        let p = t.proof(Side::Server, &c, &s);
        assert_eq!(p.len(), 64);
        assert!(!p.contains(t.expose()));
        assert!(t.check_proof(Side::Server, &c, &s, &p));
        // Another token, another side, swapped nonces, a damaged proof.
        assert!(!other.check_proof(Side::Server, &c, &s, &p));
        assert!(!t.check_proof(Side::Client, &c, &s, &p));
        assert!(!t.check_proof(Side::Server, &s, &c, &p));
        assert!(!t.check_proof(Side::Server, &c, &s, &p[..63]));
        assert!(!t.check_proof(Side::Server, &c, &s, "zz"));
        // HMAC-SHA256 as RFC 4231's test case 2 gives it.
        let key = ring::hmac::Key::new(ring::hmac::HMAC_SHA256, b"Jefe");
        assert_eq!(
            hex(ring::hmac::sign(&key, b"what do ya want for nothing?").as_ref()),
            "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843"
        );
    }

    #[test]
    fn short_or_odd_tokens_are_refused_with_the_reason() {
        let e = Token::parse("abc", "t").unwrap_err().to_string();
        assert!(e.contains("32 to 256") && e.contains("3"), "{e}");
        let e = Token::parse(&format!("{}/", "a".repeat(40)), "t")
            .unwrap_err()
            .to_string();
        assert!(e.contains("'/'"), "{e}");
        assert!(Token::parse(&format!(" {}\n", "a".repeat(40)), "t").is_ok());
    }

    #[test]
    fn token_files_must_be_private() {
        let (_d_guard, d) = temp("files");
        let f = d.join("token");
        std::fs::write(&f, "a".repeat(40)).unwrap();
        std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o644)).unwrap();
        let e = Token::read_file(&f).unwrap_err().to_string();
        assert!(e.contains("0644") && e.contains("chmod 600"), "{e}");
        std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o600)).unwrap();
        assert_eq!(Token::read_file(&f).unwrap().expose(), "a".repeat(40));
        std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o400)).unwrap();
        assert!(Token::read_file(&f).is_ok(), "0400 is stricter");
        // A symbolic link is not followed.
        let link = d.join("link");
        std::os::unix::fs::symlink(&f, &link).unwrap();
        assert!(Token::read_file(&link).is_err());
        // Created when missing, 0600, and read back the same.
        let g = d.join("new");
        let (t, created) = Token::read_or_create(&g).unwrap();
        assert!(created);
        let mode = std::fs::metadata(&g).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600);
        let (again, created) = Token::read_or_create(&g).unwrap();
        assert!(!created && again == t);
    }

    #[test]
    fn a_token_file_with_a_second_name_is_refused() {
        let (_d_guard, d) = temp("hardlink");
        let f = d.join("token");
        let (t, created) = Token::read_or_create(&f).unwrap();
        assert!(created);
        // Another name for the same file, elsewhere.
        std::fs::hard_link(&f, d.join("copy")).unwrap();
        for e in [
            Token::read_file(&f).unwrap_err(),
            Token::read_or_create(&f).unwrap_err(),
        ] {
            let text = e.to_string();
            assert!(matches!(e, NetError::NotPrivate(_)), "{text}");
            assert!(
                text.contains("token in ") && text.contains("2 names"),
                "{text}"
            );
            assert!(!text.contains(t.expose()), "{text}");
        }
        std::fs::remove_file(d.join("copy")).unwrap();
        assert_eq!(Token::read_file(&f).unwrap(), t);
    }
}
