//! The same-host rule: which `Host` and `Origin` headers are this server's
//! own. A request naming another host (DNS rebinding: a stranger's name
//! that resolves to 127.0.0.1) or coming from another origin (a page of
//! another site in the user's browser) is refused.

use std::net::{IpAddr, SocketAddr};

/// The names and port a server answers to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HostRule {
    port: u16,
    tls: bool,
    names: Vec<String>,
    any_ip: bool,
}

impl HostRule {
    /// The rule of a server bound to `bound` (its real port, after
    /// binding), speaking TLS or not: `127.0.0.1`, `localhost`, `[::1]`,
    /// the bound address and every name of `extra` (`--allow-host`), each
    /// with the bound port. A server bound to an unspecified address
    /// (`0.0.0.0`, `::`) also answers to any IP literal: those cannot be
    /// rebound, and the machine's addresses are not known in advance.
    pub fn new(bound: SocketAddr, tls: bool, extra: &[String]) -> Self {
        let mut names: Vec<String> = ["127.0.0.1", "localhost", "[::1]"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        if !bound.ip().is_unspecified() {
            names.push(ip_name(bound.ip()));
        }
        for e in extra {
            let e = e.trim();
            let e = e.strip_suffix('.').unwrap_or(e).to_ascii_lowercase();
            if !e.is_empty() {
                names.push(e);
            }
        }
        names.sort();
        names.dedup();
        Self {
            port: bound.port(),
            tls,
            names,
            any_ip: bound.ip().is_unspecified(),
        }
    }

    /// The scheme of the server's own origin.
    pub fn scheme(&self) -> &'static str {
        if self.tls {
            "https"
        } else {
            "http"
        }
    }

    /// The port.
    pub fn port(&self) -> u16 {
        self.port
    }

    /// Whether `host` (a `Host` header: `NAME[:PORT]`, `[V6][:PORT]`) is
    /// this server's: a known name, or an IP literal when bound to an
    /// unspecified address, with this server's port (a missing port is the
    /// scheme's default, 80 or 443).
    pub fn allows_host(&self, host: &str) -> bool {
        let Some((name, port)) = split_host(host) else {
            return false;
        };
        let port = port.unwrap_or(if self.tls { 443 } else { 80 });
        if port != self.port {
            return false;
        }
        // One trailing dot (a fully qualified name) is the same name.
        let name = name.strip_suffix('.').unwrap_or(name).to_ascii_lowercase();
        if self.names.contains(&name) {
            return true;
        }
        self.any_ip
            && name
                .trim_start_matches('[')
                .trim_end_matches(']')
                .parse::<IpAddr>()
                .is_ok()
    }

    /// Whether `origin` (an `Origin` header) is this server's own: its
    /// scheme, and a host [`Self::allows_host`] takes. `null` is not.
    pub fn allows_origin(&self, origin: &str) -> bool {
        let Some(rest) = origin
            .strip_prefix(self.scheme())
            .and_then(|r| r.strip_prefix("://"))
        else {
            return false;
        };
        !rest.contains('/') && self.allows_host(rest)
    }
}

/// `NAME[:PORT]` or `[V6][:PORT]` as the name (brackets kept for IPv6)
/// and the port; `None` if malformed.
fn split_host(host: &str) -> Option<(&str, Option<u16>)> {
    if host.is_empty() || host.chars().any(|c| c.is_whitespace() || c == '@') {
        return None;
    }
    if host.starts_with('[') {
        let end = host.find(']')?;
        let (name, rest) = host.split_at(end + 1);
        return match rest.strip_prefix(':') {
            Some(p) => Some((name, Some(port(p)?))),
            None if rest.is_empty() => Some((name, None)),
            None => None,
        };
    }
    match host.split_once(':') {
        Some((name, p)) if !name.is_empty() => Some((name, Some(port(p)?))),
        Some(_) => None,
        None => Some((host, None)),
    }
}

/// A port: 1 to 5 decimal digits (no sign, no spaces).
fn port(p: &str) -> Option<u16> {
    if p.is_empty() || p.len() > 5 || !p.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    p.parse().ok()
}

fn ip_name(ip: IpAddr) -> String {
    match ip {
        IpAddr::V4(a) => a.to_string(),
        IpAddr::V6(a) => format!("[{a}]"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rule(bound: &str, tls: bool, extra: &[&str]) -> HostRule {
        let extra: Vec<String> = extra.iter().map(|s| s.to_string()).collect();
        HostRule::new(bound.parse().unwrap(), tls, &extra)
    }

    #[test]
    fn the_servers_own_names_with_its_port() {
        let r = rule("127.0.0.1:8080", false, &[]);
        for ok in [
            "127.0.0.1:8080",
            "localhost:8080",
            "LOCALHOST:8080",
            "localhost.:8080",
            "[::1]:8080",
        ] {
            assert!(r.allows_host(ok), "{ok}");
        }
        for bad in [
            "attacker.evil.example:8080",
            "127.0.0.1:8081",
            "127.0.0.1",
            "",
            "x",
            "127.0.0.1:8080@evil",
            "192.168.1.5:8080",
            ":8080",
            "[::1]x",
            "localhost..:8080",
            "127.0.0.1:+8080",
            "127.0.0.1: 8080",
        ] {
            assert!(!r.allows_host(bad), "{bad}");
        }
        let r = rule("127.0.0.1:80", false, &["chair.lab"]);
        assert!(r.allows_host("127.0.0.1") && r.allows_host("chair.lab"));
    }

    #[test]
    fn remote_servers_take_ip_literals_and_named_hosts() {
        let r = rule("0.0.0.0:8443", true, &["chair.lab.example"]);
        assert!(r.allows_host("192.168.1.5:8443"));
        assert!(r.allows_host("[fe80::1]:8443"));
        assert!(r.allows_host("chair.lab.example:8443"));
        assert!(!r.allows_host("rebound.evil.example:8443"));
        let r = rule("192.168.1.5:8443", true, &[]);
        assert!(r.allows_host("192.168.1.5:8443"));
        assert!(!r.allows_host("10.0.0.1:8443"));
    }

    #[test]
    fn origins_need_the_scheme_and_a_host_of_ours() {
        let r = rule("127.0.0.1:8080", false, &[]);
        assert!(r.allows_origin("http://127.0.0.1:8080"));
        assert!(r.allows_origin("http://localhost:8080"));
        for bad in [
            "https://127.0.0.1:8080",
            "https://evil.example",
            "http://evil.example:8080",
            "null",
            "http://127.0.0.1:8080/x",
            "",
        ] {
            assert!(!r.allows_origin(bad), "{bad}");
        }
        let r = rule("127.0.0.1:8443", true, &[]);
        assert!(r.allows_origin("https://127.0.0.1:8443"));
        assert!(!r.allows_origin("http://127.0.0.1:8443"));
    }
}
