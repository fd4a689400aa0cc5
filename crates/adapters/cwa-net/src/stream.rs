//! A TCP connection, plain or inside TLS, as one stream type, so that the
//! link and the web servers (and the joystick) carry both the same way.

use crate::movable::MovableTcp;
use std::pin::Pin;
use std::sync::Arc;
use std::task::{Context, Poll};
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::TcpStream;

/// A connection: plain TCP (loopback) or TLS over TCP (`T`: a rustls
/// server or client stream).
#[derive(Debug)]
pub enum Conn<T> {
    /// Plain TCP.
    Plain(TcpStream),
    /// TLS over TCP.
    Tls(Box<T>),
}

/// A server's side of a connection (its TCP stream can move between
/// runtimes: [`ServerConn::detach`]).
pub type ServerConn = Conn<tokio_rustls::server::TlsStream<MovableTcp>>;

/// A server's connection taken off the runtime that accepted it, to be
/// [attached](Detached::attach) on the one that serves it.
#[derive(Debug)]
pub enum Detached {
    /// Plain TCP.
    Plain(std::net::TcpStream),
    /// TLS over TCP, its handshake done.
    Tls(Box<tokio_rustls::server::TlsStream<MovableTcp>>),
}

impl ServerConn {
    /// Takes the connection off the current runtime's I/O driver (what is
    /// buffered, in the kernel or in TLS, stays).
    pub fn detach(self) -> std::io::Result<Detached> {
        match self {
            Conn::Plain(t) => Ok(Detached::Plain(t.into_std()?)),
            Conn::Tls(mut s) => {
                s.get_mut().0.park()?;
                Ok(Detached::Tls(s))
            }
        }
    }
}

impl Detached {
    /// The connection on the current runtime (call it inside the runtime
    /// that serves it).
    pub fn attach(self) -> std::io::Result<ServerConn> {
        match self {
            Detached::Plain(t) => Ok(Conn::Plain(TcpStream::from_std(t)?)),
            Detached::Tls(mut s) => {
                s.get_mut().0.attach()?;
                Ok(Conn::Tls(s))
            }
        }
    }
}

/// A client's side of a connection.
pub type ClientConn = Conn<tokio_rustls::client::TlsStream<TcpStream>>;

impl<T: AsyncRead + Unpin> AsyncRead for Conn<T> {
    fn poll_read(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<std::io::Result<()>> {
        match self.get_mut() {
            Conn::Plain(s) => Pin::new(s).poll_read(cx, buf),
            Conn::Tls(s) => Pin::new(s.as_mut()).poll_read(cx, buf),
        }
    }
}

impl<T: AsyncWrite + Unpin> AsyncWrite for Conn<T> {
    fn poll_write(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<std::io::Result<usize>> {
        match self.get_mut() {
            Conn::Plain(s) => Pin::new(s).poll_write(cx, buf),
            Conn::Tls(s) => Pin::new(s.as_mut()).poll_write(cx, buf),
        }
    }

    fn poll_flush(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        match self.get_mut() {
            Conn::Plain(s) => Pin::new(s).poll_flush(cx),
            Conn::Tls(s) => Pin::new(s.as_mut()).poll_flush(cx),
        }
    }

    fn poll_shutdown(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        match self.get_mut() {
            Conn::Plain(s) => Pin::new(s).poll_shutdown(cx),
            Conn::Tls(s) => Pin::new(s.as_mut()).poll_shutdown(cx),
        }
    }
}

/// How a server takes its connections: plain, or through a TLS handshake.
#[derive(Clone)]
pub struct Acceptor(Option<tokio_rustls::TlsAcceptor>);

impl std::fmt::Debug for Acceptor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() {
            "Acceptor(tls)"
        } else {
            "Acceptor(plain)"
        })
    }
}

impl Acceptor {
    /// Plain TCP (loopback only).
    pub fn plain() -> Self {
        Self(None)
    }

    /// TLS with `config`.
    pub fn tls(config: Arc<rustls::ServerConfig>) -> Self {
        Self(Some(tokio_rustls::TlsAcceptor::from(config)))
    }

    /// Whether connections go through TLS.
    pub fn is_tls(&self) -> bool {
        self.0.is_some()
    }

    /// The connection of `tcp`, after the TLS handshake when there is one
    /// (the caller bounds its time).
    pub async fn accept(&self, tcp: TcpStream) -> std::io::Result<ServerConn> {
        match &self.0 {
            None => Ok(Conn::Plain(tcp)),
            Some(a) => Ok(Conn::Tls(Box::new(a.accept(MovableTcp::live(tcp)).await?))),
        }
    }
}

/// How long a connection (and its TLS handshake) may take.
pub const CONNECT_WITHIN: std::time::Duration = std::time::Duration::from_secs(5);

/// Connects to `addr` (keepalive and `TCP_NODELAY` on), plainly or, with
/// `tls`, through a TLS handshake that accepts only the pinned
/// certificate; all within [`CONNECT_WITHIN`].
pub async fn connect(addr: &str, tls: Option<&crate::ClientTls>) -> std::io::Result<ClientConn> {
    let go = async {
        let tcp = TcpStream::connect(addr).await?;
        crate::limits::tune_stream(&tcp)?;
        match tls {
            None => Ok(Conn::Plain(tcp)),
            Some(t) => {
                let c = tokio_rustls::TlsConnector::from(t.config.clone());
                Ok(Conn::Tls(Box::new(c.connect(t.name.clone(), tcp).await?)))
            }
        }
    };
    tokio::time::timeout(CONNECT_WITHIN, go)
        .await
        .unwrap_or_else(|_| {
            Err(std::io::Error::new(
                std::io::ErrorKind::TimedOut,
                format!("no connection within {} s", CONNECT_WITHIN.as_secs()),
            ))
        })
}
