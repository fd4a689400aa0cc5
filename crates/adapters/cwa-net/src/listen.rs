//! Listening sockets: an address held on both loopbacks, with a listen
//! queue deep enough for a flood.
//!
//! A client that names `localhost` may reach `127.0.0.1` or `[::1]`,
//! whichever its resolver puts first. A server that held only one of them
//! would leave the other to any local program, which could then take the
//! client's connection (and its token, or its frames). So a port bound on
//! a loopback address is bound on the other loopback too, and the server
//! refuses to start when either is held by another program. A machine
//! without IPv6 (binding `[::1]` fails with "address not available") has
//! no `[::1]` for anyone to hold: the IPv4 listener is then enough.

use crate::bind::resolve_all;
use crate::NetError;
use socket2::{Domain, Protocol, Socket, Type};
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, SocketAddr, TcpListener};

/// The listen queue of every listener: connections the kernel completes
/// while the server is busy wait here instead of having their SYN
/// dropped (a dropped SYN is retried by the client only after 1 s). The
/// kernel caps it at `net.core.somaxconn` (4096 on current Linux).
pub const BACKLOG: i32 = 4096;

/// Tries of a free port on both loopbacks when the port is 0 (the first
/// port the system picks may be held on the other loopback).
const PORT_TRIES: usize = 16;

/// The addresses a server binds for `addrs` (the resolved `HOST:PORT`):
/// every loopback one together with the other family's loopback
/// (`127.0.0.1` for `[::1]`, `[::1]` for any `127.x.y.z`), without
/// repeats; a non-loopback address alone (only the first: `0.0.0.0` and
/// `[::]` already cover every interface).
pub fn held_addresses(addrs: &[SocketAddr]) -> Vec<SocketAddr> {
    let mut out: Vec<SocketAddr> = Vec::new();
    let push = |a: SocketAddr, out: &mut Vec<SocketAddr>| {
        if !out.contains(&a) {
            out.push(a);
        }
    };
    for a in addrs {
        if !a.ip().is_loopback() {
            continue;
        }
        push(*a, &mut out);
        let twin: IpAddr = if a.is_ipv4() {
            Ipv6Addr::LOCALHOST.into()
        } else {
            Ipv4Addr::LOCALHOST.into()
        };
        push(SocketAddr::new(twin, a.port()), &mut out);
    }
    if out.is_empty() {
        out.extend(addrs.first().copied());
    }
    out
}

/// Binds `spec` (`HOST:PORT` of the flag `flag`) under the loopback rule
/// (beyond loopback only with `remote`, see [`crate::resolve_bind`]):
/// every address of [`held_addresses`] on the same port (port 0: the one
/// the system gives the first bind, on the others too), each listening
/// with a queue of [`BACKLOG`]. The first listener is the address to
/// announce.
///
/// Refused, naming the address, when another program holds one of them
/// (`--link [::1]:7420 is held by another program`). An IPv6 loopback
/// that does not exist on this machine is skipped.
pub fn listen(flag: &str, spec: &str, remote: bool) -> Result<Vec<TcpListener>, NetError> {
    let addrs = held_addresses(&resolve_all(flag, spec, remote)?);
    let port = addrs.first().map_or(0, SocketAddr::port);
    let tries = if port == 0 { PORT_TRIES } else { 1 };
    let mut last = NetError::Bind(format!("{flag} {spec}: names no address"));
    for _ in 0..tries {
        match listen_all(flag, &addrs) {
            Ok(ls) => return Ok(ls),
            // Port 0: the port the first bind got is held on another
            // address; another port is tried.
            Err(Taken::Other(e)) if port == 0 => last = e,
            Err(Taken::First(e) | Taken::Other(e)) => return Err(e),
        }
    }
    Err(last)
}

/// Why [`listen_all`] failed: at the first address, or at a later one
/// (where, with port 0, another port may do).
enum Taken {
    First(NetError),
    Other(NetError),
}

fn listen_all(flag: &str, addrs: &[SocketAddr]) -> Result<Vec<TcpListener>, Taken> {
    let mut out: Vec<TcpListener> = Vec::new();
    let mut port = 0;
    for a in addrs {
        let at = if port == 0 {
            *a
        } else {
            SocketAddr::new(a.ip(), port)
        };
        match bind_one(at) {
            Ok(l) => {
                if port == 0 {
                    port = l
                        .local_addr()
                        .map_err(|e| Taken::First(NetError::Bind(format!("{flag} {at}: {e}"))))?
                        .port();
                }
                out.push(l);
            }
            // No IPv6 loopback here: nobody can hold it either.
            Err(e) if at.is_ipv6() && absent(&e) => {}
            Err(e) => {
                let why = if e.kind() == std::io::ErrorKind::AddrInUse {
                    NetError::Bind(format!("{flag} {at} is held by another program"))
                } else {
                    NetError::Bind(format!("{flag} {at}: {e}"))
                };
                return Err(if out.is_empty() {
                    Taken::First(why)
                } else {
                    Taken::Other(why)
                });
            }
        }
    }
    if out.is_empty() {
        let list: Vec<String> = addrs.iter().map(|a| a.to_string()).collect();
        return Err(Taken::First(NetError::Bind(format!(
            "{flag}: none of {} exists on this machine",
            list.join(", ")
        ))));
    }
    Ok(out)
}

/// Whether `e` says the address does not exist here (no IPv6).
fn absent(e: &std::io::Error) -> bool {
    e.kind() == std::io::ErrorKind::AddrNotAvailable || e.raw_os_error() == Some(libc::EAFNOSUPPORT)
}

/// One listener on `at`: non-blocking (ready for tokio), `SO_REUSEADDR`
/// as std sets it (a restart binds at once over old connections in
/// TIME_WAIT; a live listener still refuses the bind), IPv6 only on an
/// IPv6 loopback, queue [`BACKLOG`].
fn bind_one(at: SocketAddr) -> std::io::Result<TcpListener> {
    let s = Socket::new(Domain::for_address(at), Type::STREAM, Some(Protocol::TCP))?;
    s.set_reuse_address(true)?;
    if at.is_ipv6() && at.ip().is_loopback() {
        s.set_only_v6(true)?;
    }
    s.bind(&at.into())?;
    s.listen(BACKLOG)?;
    s.set_nonblocking(true)?;
    Ok(s.into())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn a(s: &str) -> SocketAddr {
        s.parse().unwrap()
    }

    #[test]
    fn a_loopback_is_held_with_its_twin() {
        assert_eq!(
            held_addresses(&[a("127.0.0.1:80")]),
            [a("127.0.0.1:80"), a("[::1]:80")]
        );
        assert_eq!(
            held_addresses(&[a("[::1]:80")]),
            [a("[::1]:80"), a("127.0.0.1:80")]
        );
        assert_eq!(
            held_addresses(&[a("[::1]:80"), a("127.0.0.1:80")]),
            [a("[::1]:80"), a("127.0.0.1:80")]
        );
        assert_eq!(
            held_addresses(&[a("127.3.4.5:80")]),
            [a("127.3.4.5:80"), a("[::1]:80")]
        );
        assert_eq!(held_addresses(&[a("0.0.0.0:80")]), [a("0.0.0.0:80")]);
    }

    /// Whether this machine has an IPv6 loopback.
    fn has_v6() -> bool {
        std::net::TcpListener::bind("[::1]:0").is_ok()
    }

    #[test]
    fn port_zero_is_the_same_port_on_both_loopbacks() {
        let ls = listen("--link", "127.0.0.1:0", false).unwrap();
        let addrs: Vec<SocketAddr> = ls.iter().map(|l| l.local_addr().unwrap()).collect();
        assert_eq!(addrs[0].ip(), IpAddr::from(Ipv4Addr::LOCALHOST));
        if has_v6() {
            assert_eq!(addrs.len(), 2, "{addrs:?}");
            assert_eq!(addrs[1].ip(), IpAddr::from(Ipv6Addr::LOCALHOST));
            assert_eq!(addrs[0].port(), addrs[1].port());
        }
        for l in &ls {
            // Each answers.
            std::net::TcpStream::connect(l.local_addr().unwrap()).unwrap();
        }
    }

    #[test]
    fn a_squatter_on_either_loopback_is_named() {
        if !has_v6() {
            return;
        }
        let squat = std::net::TcpListener::bind("[::1]:0").unwrap();
        let port = squat.local_addr().unwrap().port();
        for spec in [format!("127.0.0.1:{port}"), format!("localhost:{port}")] {
            let e = listen("--link", &spec, false).unwrap_err().to_string();
            assert_eq!(
                e,
                format!("--link [::1]:{port} is held by another program"),
                "{spec}"
            );
        }
        let squat4 = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        let port4 = squat4.local_addr().unwrap().port();
        let e = listen("--http", &format!("[::1]:{port4}"), false)
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            format!("--http 127.0.0.1:{port4} is held by another program")
        );
    }

    #[test]
    fn the_rule_still_refuses_beyond_loopback() {
        let e = listen("--link", "0.0.0.0:0", false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a loopback"), "{e}");
    }
}
