//! The loopback rule: a server binds beyond loopback only when asked to
//! serve remote clients, and then only over TLS.

use crate::NetError;
use std::net::{SocketAddr, ToSocketAddrs};

/// Resolves the address `spec` of the flag `flag` (`HOST:PORT`; a name
/// such as `localhost` is looked up) and applies the loopback rule: every
/// address it names must be loopback (127.0.0.0/8 or ::1) unless `remote`
/// is set. Returns the first address ([`crate::listen()`] binds them all,
/// with both loopbacks).
pub fn resolve_bind(flag: &str, spec: &str, remote: bool) -> Result<SocketAddr, NetError> {
    let addrs = resolve_all(flag, spec, remote)?;
    addrs
        .first()
        .copied()
        .ok_or_else(|| NetError::Bind(format!("{flag} {spec}: names no address")))
}

/// Every address `spec` names (at least one), under the loopback rule of
/// [`resolve_bind`].
pub fn resolve_all(flag: &str, spec: &str, remote: bool) -> Result<Vec<SocketAddr>, NetError> {
    let addrs: Vec<SocketAddr> = spec
        .to_socket_addrs()
        .map_err(|e| NetError::Bind(format!("{flag} {spec}: {e} (expected HOST:PORT)")))?
        .collect();
    if addrs.is_empty() {
        return Err(NetError::Bind(format!("{flag} {spec}: names no address")));
    }
    if !remote {
        if let Some(a) = addrs.iter().find(|a| !a.ip().is_loopback()) {
            return Err(NetError::Bind(format!(
                "{flag} {spec}: {} is not a loopback address, so anyone on the network could \
                 reach the chair; serve remote clients only with --remote, which turns TLS on \
                 (see docs/SECURITY.md)",
                a.ip()
            )));
        }
    }
    Ok(addrs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_loopback_without_remote() {
        assert_eq!(
            resolve_bind("--http", "127.0.0.1:0", false).unwrap(),
            "127.0.0.1:0".parse::<SocketAddr>().unwrap()
        );
        assert!(resolve_bind("--http", "[::1]:8080", false).is_ok());
        assert!(resolve_bind("--http", "127.3.4.5:8080", false).is_ok());
        for spec in ["0.0.0.0:8080", "192.168.1.20:7420", "[::]:8080"] {
            let e = resolve_bind("--link", spec, false).unwrap_err().to_string();
            assert!(
                e.contains("--link") && e.contains("not a loopback") && e.contains("--remote"),
                "{e}"
            );
            assert!(resolve_bind("--link", spec, true).is_ok());
        }
        let e = resolve_bind("--http", "nonsense", false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("--http nonsense"), "{e}");
    }
}
