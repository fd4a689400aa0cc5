//! A TCP connection, plain or inside TLS, as one stream type, so that the
//! link and the web servers (and the joystick) carry both the same way.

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

/// A server's side of a connection.
pub type ServerConn = Conn<tokio_rustls::server::TlsStream<TcpStream>>;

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
            Some(a) => Ok(Conn::Tls(Box::new(a.accept(tcp).await?))),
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
