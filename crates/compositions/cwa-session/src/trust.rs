//! What the trust flags ([`NetArgs`]) resolve to once a run: the token,
//! and with `--remote` the TLS identity (see docs/SECURITY.md).

use crate::flags::NetArgs;
use crate::SessionError;
use cwa_net::{TlsIdentity, Token};
use std::sync::Arc;

/// What a run trusts, resolved once (an `experiment serve` keeps it from
/// trial to trial, so that a joystick reconnects with the same token).
#[derive(Debug, Clone)]
pub struct Trust {
    /// The flags.
    pub args: NetArgs,
    /// The run's token.
    pub token: Arc<Token>,
    /// Where it came from (for the message).
    pub token_source: String,
    /// With `--remote`: the TLS identity.
    pub tls: Option<Arc<TlsIdentity>>,
}

impl Trust {
    /// Resolves `args`: the token (read, made in its file, or fresh) and,
    /// with `--remote`, the certificate (`names`: the SANs of a
    /// self-signed one).
    pub fn resolve(args: &NetArgs, names: &[String]) -> Result<Self, SessionError> {
        args.validate()?;
        let (token, token_source) = match &args.token_file {
            Some(f) => {
                let (t, made) = Token::read_or_create(f)
                    .map_err(|e| SessionError::flag("--token-file", e.to_string()))?;
                let how = if made { "made in" } else { "read from" };
                (t, format!("{how} {}", f.display()))
            }
            None => (Token::generate()?, "fresh for this run".to_string()),
        };
        let tls = if args.remote {
            let id = match (&args.tls_cert, &args.tls_key) {
                (Some(c), Some(k)) => TlsIdentity::load(c, k)?,
                _ => {
                    let mut all: Vec<String> = ["localhost", "127.0.0.1", "::1"]
                        .iter()
                        .map(|s| s.to_string())
                        .collect();
                    all.extend(names.iter().cloned());
                    all.extend(args.allow_host.iter().cloned());
                    all.sort();
                    all.dedup();
                    let (id, made) = TlsIdentity::self_signed_in(&args.tls_dir, &all)?;
                    if made {
                        eprintln!(
                            "made a self-signed certificate in {} (kept for the next runs)",
                            args.tls_dir.display()
                        );
                    }
                    id
                }
            };
            Some(Arc::new(id))
        } else {
            None
        };
        Ok(Self {
            args: args.clone(),
            token: Arc::new(token),
            token_source,
            tls,
        })
    }

    /// The link's admission of this run, round its gate.
    pub fn link_admission(&self) -> Result<cwa_link::server::Admission, SessionError> {
        let mut a = cwa_link::server::Admission::new(
            self.token.clone(),
            cwa_net::Gate::new(self.args.max_link_clients, cwa_link::server::PENDING_PLACES),
        );
        if let Some(id) = &self.tls {
            a.acceptor = cwa_net::Acceptor::tls(id.server_config(&[])?);
        }
        Ok(a)
    }

    /// The web side's acceptor (ALPN http/1.1 over TLS).
    pub fn web_acceptor(&self) -> Result<cwa_net::Acceptor, SessionError> {
        Ok(match &self.tls {
            Some(id) => cwa_net::Acceptor::tls(id.server_config(&[b"http/1.1"])?),
            None => cwa_net::Acceptor::plain(),
        })
    }

    /// The web side's caps: the watchers of the flags, and a connection
    /// cap that leaves half of the open-file limit `nofile` free.
    pub fn web_limits(&self, nofile: Option<u64>) -> cwa_web::WebLimits {
        let d = cwa_web::WebLimits::default();
        let by_files = nofile.map_or(d.max_connections, |n| {
            ((n / 2).saturating_sub(128)).max(64) as usize
        });
        cwa_web::WebLimits {
            max_watchers: self.args.max_watchers,
            max_connections: d.max_connections.min(by_files),
            ..d
        }
    }
}
