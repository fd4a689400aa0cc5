//! TLS for remote clients (rustls with the ring provider): the server's
//! certificate, given as PEM files or made once (self-signed, rcgen) and
//! kept in a folder so that its fingerprint stays the same from run to
//! run; and the client side, which trusts exactly one certificate, named
//! by its SHA-256 fingerprint (pinning), whoever signed it.

use crate::pem_files::{read_kept, read_named, CERT_FILE, KEY_FILE};
use crate::token::{folder_error, hex};
use crate::NetError;
use cwa_folder::Folder;
use rustls::client::danger::{HandshakeSignatureValid, ServerCertVerified, ServerCertVerifier};
use rustls::pki_types::pem::PemObject;
use rustls::pki_types::{CertificateDer, PrivateKeyDer, ServerName, UnixTime};
use rustls::{DigitallySignedStruct, SignatureScheme};
use std::path::Path;
use std::sync::Arc;

/// The SHA-256 of a certificate's DER bytes, written `sha256:` and 64
/// lowercase hex digits.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Fingerprint(pub [u8; 32]);

impl Fingerprint {
    /// The fingerprint of the certificate `der`.
    pub fn of(der: &[u8]) -> Self {
        let d = ring::digest::digest(&ring::digest::SHA256, der);
        let mut out = [0u8; 32];
        out.copy_from_slice(d.as_ref());
        Self(out)
    }

    /// Parses `sha256:HEX` (64 hex digits, either case; the colons that
    /// `openssl x509 -fingerprint` puts between bytes are accepted).
    pub fn parse(text: &str) -> Result<Self, NetError> {
        let bad = || {
            NetError::BadPin(format!(
                "{text:?}: expected sha256: and 64 hex digits, as `cwa serve` prints it"
            ))
        };
        let hexes: String = text
            .trim()
            .strip_prefix("sha256:")
            .or_else(|| text.trim().strip_prefix("SHA256:"))
            .ok_or_else(bad)?
            .chars()
            .filter(|c| *c != ':')
            .collect();
        if hexes.len() != 64 || !hexes.chars().all(|c| c.is_ascii_hexdigit()) {
            return Err(bad());
        }
        let mut out = [0u8; 32];
        for (i, b) in out.iter_mut().enumerate() {
            *b = u8::from_str_radix(&hexes[2 * i..2 * i + 2], 16).map_err(|_| bad())?;
        }
        Ok(Self(out))
    }
}

impl std::fmt::Display for Fingerprint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "sha256:{}", hex(&self.0))
    }
}

impl std::fmt::Debug for Fingerprint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{self}")
    }
}

/// A server's certificate chain and private key.
#[derive(Debug)]
pub struct TlsIdentity {
    certs: Vec<CertificateDer<'static>>,
    key: PrivateKeyDer<'static>,
    fingerprint: Fingerprint,
}

impl TlsIdentity {
    /// Reads a PEM certificate chain (the server's first) and a PEM
    /// private key; the key's file must be private (mode 0600 or
    /// stricter) and have one name. Each file is opened once and checked
    /// through that descriptor.
    pub fn load(cert: &Path, key: &Path) -> Result<Self, NetError> {
        let cert_pem = read_named(cert, false)?;
        let key_pem = read_named(key, true)?;
        Self::from_pem(
            &cert_pem,
            &cert.display().to_string(),
            &key_pem,
            &key.display().to_string(),
        )
    }

    /// The identity of the PEM bytes `cert_pem` and `key_pem` (named
    /// `cert_what` and `key_what` in errors).
    fn from_pem(
        cert_pem: &[u8],
        cert_what: &str,
        key_pem: &[u8],
        key_what: &str,
    ) -> Result<Self, NetError> {
        let certs: Vec<CertificateDer<'static>> = CertificateDer::pem_slice_iter(cert_pem)
            .collect::<Result<_, _>>()
            .map_err(|e| NetError::Tls(format!("{cert_what}: {e}")))?;
        let first = certs
            .first()
            .ok_or_else(|| NetError::Tls(format!("{cert_what}: holds no PEM certificate")))?;
        let fingerprint = Fingerprint::of(first.as_ref());
        let key = PrivateKeyDer::from_pem_slice(key_pem)
            .map_err(|e| NetError::Tls(format!("{key_what}: {e}")))?;
        let id = Self {
            certs,
            key,
            fingerprint,
        };
        // Refuse a key that does not go with the certificate now, not at
        // the first client.
        id.server_config(&[])?;
        Ok(id)
    }

    /// The self-signed identity kept in `dir` (`cert.pem`, `key.pem`),
    /// made there first when it is missing, for the names `names` (DNS
    /// names or IP addresses). Returns it and whether it was made now.
    ///
    /// The folder is opened once (a symbolic link refused) and must be
    /// this user's and writable by it alone; the files are read and made
    /// relative to it, each a regular file with one name, the key
    /// private.
    pub fn self_signed_in(dir: &Path, names: &[String]) -> Result<(Self, bool), NetError> {
        let label = format!("the TLS folder {}", dir.display());
        let folder = Folder::open_or_make(dir, label, 0o700).map_err(folder_error)?;
        // A kept identity is trusted only in a folder that only we can
        // change: else someone could swap the certificate.
        let meta = folder.metadata().map_err(folder_error)?;
        check_unwritable_by_others(&meta, &dir.display().to_string())?;
        let kept = [CERT_FILE, KEY_FILE]
            .iter()
            .map(|f| folder.entry(f).map(|e| e.is_some()))
            .collect::<Result<Vec<bool>, _>>()
            .map_err(folder_error)?;
        if kept.contains(&true) {
            let cert = read_kept(&folder, CERT_FILE, false)?;
            let key = read_kept(&folder, KEY_FILE, true)?;
            let id = Self::from_pem(&cert, &folder.what(CERT_FILE), &key, &folder.what(KEY_FILE))?;
            return Ok((id, false));
        }
        let made = rcgen::generate_simple_self_signed(names.to_vec())
            .map_err(|e| NetError::Tls(format!("making a self-signed certificate: {e}")))?;
        let key = made.key_pair.serialize_pem();
        let cert = made.cert.pem();
        folder
            .write_new(KEY_FILE, key.as_bytes(), 0o600)
            .and_then(|()| folder.write_new(CERT_FILE, cert.as_bytes(), 0o644))
            .map_err(folder_error)?;
        let id = Self::from_pem(
            cert.as_bytes(),
            &folder.what(CERT_FILE),
            key.as_bytes(),
            &folder.what(KEY_FILE),
        )?;
        Ok((id, true))
    }

    /// The certificate's fingerprint.
    pub fn fingerprint(&self) -> Fingerprint {
        self.fingerprint
    }

    /// A rustls server configuration with this identity (TLS 1.2 and
    /// 1.3, no client certificates) offering the ALPN protocols `alpn`.
    pub fn server_config(&self, alpn: &[&[u8]]) -> Result<Arc<rustls::ServerConfig>, NetError> {
        let mut c = rustls::ServerConfig::builder_with_provider(provider())
            .with_safe_default_protocol_versions()
            .map_err(|e| NetError::Tls(e.to_string()))?
            .with_no_client_auth()
            .with_single_cert(self.certs.clone(), self.key.clone_key())
            .map_err(|e| NetError::Tls(format!("the certificate and key: {e}")))?;
        c.alpn_protocols = alpn.iter().map(|p| p.to_vec()).collect();
        Ok(Arc::new(c))
    }
}

/// Refuses a folder that is not the current user's, or that its group or
/// others may write into.
fn check_unwritable_by_others(meta: &std::fs::Metadata, what: &str) -> Result<(), NetError> {
    use std::os::unix::fs::MetadataExt;
    let mode = meta.mode() & 0o777;
    // SAFETY: geteuid has no preconditions.
    let me = unsafe { libc::geteuid() };
    if meta.uid() != me || mode & 0o022 != 0 {
        return Err(NetError::NotPrivate(format!(
            "{what}: mode {mode:04o}, owner {}: the certificate's folder must be this user's and writable by it alone (chmod 700 {what})",
            meta.uid()
        )));
    }
    Ok(())
}

/// rustls's ring provider. rustls marks it deprecated because ring has no
/// post-quantum key exchange; the other provider (aws-lc-rs) needs cmake
/// and builds several times longer, which these 2-core machines and CI
/// cannot afford. Classical ECDHE (X25519, P-256) protects the link.
#[allow(deprecated)]
fn provider() -> Arc<rustls::crypto::CryptoProvider> {
    Arc::new(rustls::crypto::ring::default_provider())
}

/// Trusts exactly the certificate with one fingerprint (and checks that
/// the server holds its key: the handshake's signatures are verified).
#[derive(Debug)]
struct Pinned {
    pin: Fingerprint,
    algorithms: rustls::crypto::WebPkiSupportedAlgorithms,
}

impl ServerCertVerifier for Pinned {
    fn verify_server_cert(
        &self,
        end_entity: &CertificateDer<'_>,
        _intermediates: &[CertificateDer<'_>],
        _server_name: &ServerName<'_>,
        _ocsp_response: &[u8],
        _now: UnixTime,
    ) -> Result<ServerCertVerified, rustls::Error> {
        let got = Fingerprint::of(end_entity.as_ref());
        if got == self.pin {
            Ok(ServerCertVerified::assertion())
        } else {
            Err(rustls::Error::General(format!(
                "the server's certificate is {got}, not the pinned {}",
                self.pin
            )))
        }
    }

    fn verify_tls12_signature(
        &self,
        message: &[u8],
        cert: &CertificateDer<'_>,
        dss: &DigitallySignedStruct,
    ) -> Result<HandshakeSignatureValid, rustls::Error> {
        rustls::crypto::verify_tls12_signature(message, cert, dss, &self.algorithms)
    }

    fn verify_tls13_signature(
        &self,
        message: &[u8],
        cert: &CertificateDer<'_>,
        dss: &DigitallySignedStruct,
    ) -> Result<HandshakeSignatureValid, rustls::Error> {
        rustls::crypto::verify_tls13_signature(message, cert, dss, &self.algorithms)
    }

    fn supported_verify_schemes(&self) -> Vec<SignatureScheme> {
        self.algorithms.supported_schemes()
    }
}

/// A rustls client configuration that accepts only the certificate whose
/// fingerprint is `pin`, offering the ALPN protocols `alpn`.
pub fn pinned_client_config(
    pin: Fingerprint,
    alpn: &[&[u8]],
) -> Result<Arc<rustls::ClientConfig>, NetError> {
    let provider = provider();
    let verifier = Arc::new(Pinned {
        pin,
        algorithms: provider.signature_verification_algorithms,
    });
    let mut c = rustls::ClientConfig::builder_with_provider(provider)
        .with_safe_default_protocol_versions()
        .map_err(|e| NetError::Tls(e.to_string()))?
        .dangerous()
        .with_custom_certificate_verifier(verifier)
        .with_no_client_auth();
    c.alpn_protocols = alpn.iter().map(|p| p.to_vec()).collect();
    Ok(Arc::new(c))
}

/// The TLS server name for `host` (a DNS name or an IP address; with a
/// pinned certificate it is not what is checked).
pub fn server_name(host: &str) -> Result<ServerName<'static>, NetError> {
    let h = host.trim_start_matches('[').trim_end_matches(']');
    ServerName::try_from(h.to_string())
        .map_err(|e| NetError::Tls(format!("{host}: not a host name: {e}")))
}

/// A client's TLS: the configuration trusting one pinned certificate, and
/// the name of the server it connects to.
#[derive(Debug, Clone)]
pub struct ClientTls {
    /// The rustls configuration.
    pub config: Arc<rustls::ClientConfig>,
    /// The server's name.
    pub name: ServerName<'static>,
}

impl ClientTls {
    /// TLS to `host` trusting only the certificate `pin`, offering `alpn`.
    pub fn pinned(pin: Fingerprint, host: &str, alpn: &[&[u8]]) -> Result<Self, NetError> {
        Ok(Self {
            config: pinned_client_config(pin, alpn)?,
            name: server_name(host)?,
        })
    }

    /// TLS to the host of `addr` (`HOST:PORT`) trusting only `pin`.
    pub fn pinned_for_addr(pin: Fingerprint, addr: &str, alpn: &[&[u8]]) -> Result<Self, NetError> {
        let host = match addr.rsplit_once(':') {
            Some((h, _)) => h,
            None => addr,
        };
        Self::pinned(pin, host, alpn)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    #[test]
    fn fingerprints_print_and_parse() {
        let f = Fingerprint::of(b"x");
        let s = f.to_string();
        assert!(s.starts_with("sha256:") && s.len() == 7 + 64, "{s}");
        assert_eq!(Fingerprint::parse(&s).unwrap(), f);
        assert_eq!(
            Fingerprint::parse(&s.to_uppercase().replace("SHA256", "sha256")).unwrap(),
            f
        );
        let colons: Vec<String> = f.0.iter().map(|b| format!("{b:02X}")).collect();
        assert_eq!(
            Fingerprint::parse(&format!("sha256:{}", colons.join(":"))).unwrap(),
            f
        );
        for bad in ["", "sha256:", "md5:00", &s[..s.len() - 1], &format!("{s}0")] {
            assert!(Fingerprint::parse(bad).is_err(), "{bad}");
        }
        // SHA-256 of "x", as `printf x | sha256sum` gives it.
        assert_eq!(
            s,
            "sha256:2d711642b726b04401627ca9fbac32f5c8530fb1903cc4db02258717921a4881"
        );
    }

    #[test]
    fn a_self_signed_identity_is_kept_and_its_key_private() {
        let d_guard = tempfile::Builder::new()
            .prefix("cwa-net-tls-")
            .tempdir()
            .unwrap();
        let d = d_guard.path().join("out");
        let names = vec!["localhost".to_string(), "127.0.0.1".to_string()];
        let (a, made) = TlsIdentity::self_signed_in(&d, &names).unwrap();
        assert!(made);
        let (b, made) = TlsIdentity::self_signed_in(&d, &names).unwrap();
        assert!(!made);
        assert_eq!(a.fingerprint(), b.fingerprint(), "the same from run to run");
        let mode = std::fs::metadata(d.join("key.pem"))
            .unwrap()
            .permissions()
            .mode()
            & 0o777;
        assert_eq!(mode, 0o600);
        std::fs::set_permissions(d.join("key.pem"), std::fs::Permissions::from_mode(0o644))
            .unwrap();
        let e = TlsIdentity::self_signed_in(&d, &names)
            .unwrap_err()
            .to_string();
        assert!(e.contains("key.pem") && e.contains("0644"), "{e}");
    }

    #[test]
    fn a_kept_key_with_a_second_name_or_a_linked_folder_is_refused() {
        let d_guard = tempfile::Builder::new()
            .prefix("cwa-net-tls-links-")
            .tempdir()
            .unwrap();
        let d = d_guard.path().to_path_buf();
        let tls = d.join("tls");
        let names = vec!["localhost".to_string()];
        let (a, _) = TlsIdentity::self_signed_in(&tls, &names).unwrap();
        // The key with a second name outside the folder.
        std::fs::hard_link(tls.join("key.pem"), d.join("key-copy.pem")).unwrap();
        let e = TlsIdentity::self_signed_in(&tls, &names)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("key.pem in the TLS folder") && e.contains("2 names"),
            "{e}"
        );
        let e = TlsIdentity::load(&tls.join("cert.pem"), &tls.join("key.pem"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("key.pem") && e.contains("2 names"), "{e}");
        std::fs::remove_file(d.join("key-copy.pem")).unwrap();
        let (b, made) = TlsIdentity::self_signed_in(&tls, &names).unwrap();
        assert!(!made && a.fingerprint() == b.fingerprint());
        // The folder a symbolic link: refused, nothing made in its target.
        std::fs::rename(&tls, d.join("real")).unwrap();
        std::os::unix::fs::symlink(d.join("real"), &tls).unwrap();
        let e = TlsIdentity::self_signed_in(&tls, &names)
            .unwrap_err()
            .to_string();
        assert!(e.contains("symbolic link"), "{e}");
    }
}
