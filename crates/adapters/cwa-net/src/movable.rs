//! A TCP stream that can move from one tokio runtime to another.
//!
//! A tokio stream is registered with the I/O driver of the runtime that
//! made it: its readiness is found by that runtime's thread. The servers
//! accept and handshake on a thread of their own (see [`crate::intake`])
//! and serve on another; the stream is *parked* (taken off the first
//! runtime's driver) before it is handed over, and *attached* to the
//! runtime that serves it, so that the driver's frames never wait for the
//! handshake thread. Inside a TLS stream it moves without its TLS state
//! being touched.

use std::pin::Pin;
use std::task::{Context, Poll};
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::TcpStream;

/// A TCP stream, live on a runtime or parked between two.
#[derive(Debug)]
pub struct MovableTcp(Place);

#[derive(Debug)]
enum Place {
    Live(TcpStream),
    Parked(std::net::TcpStream),
    /// A park or an attach failed half-way: the stream is lost.
    Lost,
}

fn not_live() -> std::io::Error {
    std::io::Error::new(
        std::io::ErrorKind::NotConnected,
        "the connection is between two runtimes",
    )
}

impl MovableTcp {
    /// `tcp`, live on the runtime it was made on.
    pub fn live(tcp: TcpStream) -> Self {
        Self(Place::Live(tcp))
    }

    /// Takes the stream off its runtime's I/O driver (it can be sent to
    /// another thread and [attached](Self::attach) there). Parking a
    /// parked stream does nothing.
    pub fn park(&mut self) -> std::io::Result<()> {
        match std::mem::replace(&mut self.0, Place::Lost) {
            Place::Live(t) => {
                self.0 = Place::Parked(t.into_std()?);
                Ok(())
            }
            other => {
                self.0 = other;
                Ok(())
            }
        }
    }

    /// Registers a parked stream with the current runtime's I/O driver
    /// (call it inside the runtime that will serve it). Attaching a live
    /// stream does nothing.
    pub fn attach(&mut self) -> std::io::Result<()> {
        match std::mem::replace(&mut self.0, Place::Lost) {
            Place::Parked(s) => {
                self.0 = Place::Live(TcpStream::from_std(s)?);
                Ok(())
            }
            Place::Live(t) => {
                self.0 = Place::Live(t);
                Ok(())
            }
            Place::Lost => Err(not_live()),
        }
    }

    /// The live stream, if it is live.
    pub fn get_ref(&self) -> Option<&TcpStream> {
        match &self.0 {
            Place::Live(t) => Some(t),
            _ => None,
        }
    }
}

impl AsyncRead for MovableTcp {
    fn poll_read(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<std::io::Result<()>> {
        match &mut self.get_mut().0 {
            Place::Live(t) => Pin::new(t).poll_read(cx, buf),
            _ => Poll::Ready(Err(not_live())),
        }
    }
}

impl AsyncWrite for MovableTcp {
    fn poll_write(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<std::io::Result<usize>> {
        match &mut self.get_mut().0 {
            Place::Live(t) => Pin::new(t).poll_write(cx, buf),
            _ => Poll::Ready(Err(not_live())),
        }
    }

    fn poll_flush(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        match &mut self.get_mut().0 {
            Place::Live(t) => Pin::new(t).poll_flush(cx),
            _ => Poll::Ready(Err(not_live())),
        }
    }

    fn poll_shutdown(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        match &mut self.get_mut().0 {
            Place::Live(t) => Pin::new(t).poll_shutdown(cx),
            _ => Poll::Ready(Err(not_live())),
        }
    }
}
