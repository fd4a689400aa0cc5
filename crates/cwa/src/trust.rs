//! The servers' trust flags (shared by `cwa serve`, `cwa ros2` and
//! `cwa experiment serve`) and what they resolve to once a run: the token,
//! and with `--remote` the TLS identity (see docs/SECURITY.md).

use anyhow::{bail, Context, Result};
use cwa_net::{TlsIdentity, Token};
use std::path::PathBuf;
use std::sync::Arc;

/// The flags (flattened into each serving command).
#[derive(clap::Args, Debug, Clone)]
pub struct NetArgs {
    /// Read the run's token from this file (mode 0600 or stricter; made with a fresh token
    /// when missing) instead of making a fresh one. Share it with `cwa joystick --token-file`.
    #[arg(long)]
    pub token_file: Option<PathBuf>,
    /// Serve clients beyond loopback (the joystick computer on the lab's network): both
    /// servers then speak TLS. Without it, a non-loopback --link or --http is refused.
    #[arg(long)]
    pub remote: bool,
    /// With --remote: the server's certificate chain (PEM) …
    #[arg(long, requires = "tls_key")]
    pub tls_cert: Option<PathBuf>,
    /// … and its private key (PEM, mode 0600 or stricter).
    #[arg(long, requires = "tls_cert")]
    pub tls_key: Option<PathBuf>,
    /// With --remote and no --tls-cert: the folder of the self-signed certificate made on the
    /// first run and kept, so that its fingerprint stays the same from run to run.
    #[arg(long, default_value = "out/tls")]
    pub tls_dir: PathBuf,
    /// Also answer HTTP requests naming this host (a DNS name of this machine, as clients type
    /// it); repeatable. 127.0.0.1, localhost, [::1] and the bound address always are.
    #[arg(long = "allow-host", value_name = "NAME")]
    pub allow_host: Vec<String>,
    /// Link clients at most (TCP joysticks that have shown the token); more are refused
    /// ("server full"). Up to 128 more may be saying hello, the oldest pushed out by a newcomer.
    #[arg(long, default_value_t = 4)]
    pub max_link_clients: usize,
    /// State streams (/ws) at most, and GUI pages on /link at most; more get HTTP 503.
    #[arg(long, default_value_t = 16)]
    pub max_watchers: usize,
    /// A driver whose stick has been silent this long loses the driver's seat, s.
    #[arg(long, default_value_t = 3.0)]
    pub seat_release_s: f64,
}

impl NetArgs {
    /// Checks the numbers, naming the flag.
    pub fn validate(&self) -> Result<()> {
        if !(1..=1024).contains(&self.max_link_clients) {
            bail!(
                "--max-link-clients must be in [1, 1024], got {}",
                self.max_link_clients
            );
        }
        if !(1..=4096).contains(&self.max_watchers) {
            bail!(
                "--max-watchers must be in [1, 4096], got {}",
                self.max_watchers
            );
        }
        if !(self.seat_release_s.is_finite()
            && self.seat_release_s > 0.0
            && self.seat_release_s <= 600.0)
        {
            bail!(
                "--seat-release-s must be in (0, 600] s, got {}",
                self.seat_release_s
            );
        }
        if !self.remote && self.tls_cert.is_some() {
            bail!("--tls-cert is for --remote (plain TCP is used only on loopback)");
        }
        Ok(())
    }
}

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
    pub fn resolve(args: &NetArgs, names: &[String]) -> Result<Self> {
        args.validate()?;
        let (token, token_source) = match &args.token_file {
            Some(f) => {
                let (t, made) = Token::read_or_create(f).with_context(|| "--token-file")?;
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
    pub fn link_admission(&self) -> Result<cwa_link::server::Admission> {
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
    pub fn web_acceptor(&self) -> Result<cwa_net::Acceptor> {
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
