//! The flood benchmarks' connections to a served link: plain TCP or TLS
//! with the server's pinned certificate, as a blocking reader and writer
//! (the driver writes a frame, then reads its reply), and one TLS
//! handshake timed.

use crate::{Context, Result};
use std::io::{BufReader, Read, Write};
use std::net::TcpStream;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// A blocking TLS client stream.
type Tls = rustls::StreamOwned<rustls::ClientConnection, TcpStream>;

/// One half of a TLS stream shared by the driver's reader and writer
/// (never used at once: a frame is written, then its reply read).
struct Half(Arc<Mutex<Tls>>);

impl Read for Half {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        self.0
            .lock()
            .map_err(|_| std::io::Error::other("the TLS stream's lock"))?
            .read(buf)
    }
}

impl Write for Half {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0
            .lock()
            .map_err(|_| std::io::Error::other("the TLS stream's lock"))?
            .write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.0
            .lock()
            .map_err(|_| std::io::Error::other("the TLS stream's lock"))?
            .flush()
    }
}

/// The driver's reader (lines) and writer.
pub type LinkHalves = (BufReader<Box<dyn Read + Send>>, Box<dyn Write + Send>);

/// A TCP connection to `addr` with `TCP_NODELAY` and a 5 s read limit.
fn tcp(addr: &str) -> Result<TcpStream> {
    let s = TcpStream::connect(addr)?;
    s.set_nodelay(true)?;
    s.set_read_timeout(Some(Duration::from_secs(5)))?;
    s.set_write_timeout(Some(Duration::from_secs(5)))?;
    Ok(s)
}

/// A TLS stream to `addr` trusting `tls`, its handshake done.
fn tls_stream(addr: &str, tls: &cwa_net::ClientTls) -> Result<Tls> {
    let mut s = tcp(addr)?;
    let mut conn = rustls::ClientConnection::new(tls.config.clone(), tls.name.clone())
        .with_context(|| format!("TLS to {addr}"))?;
    while conn.is_handshaking() {
        conn.complete_io(&mut s)?;
    }
    Ok(rustls::StreamOwned::new(conn, s))
}

/// The link at `addr` as the driver's reader and writer: plain, or TLS
/// trusting `tls`.
pub fn open_link(addr: &str, tls: Option<&cwa_net::ClientTls>) -> Result<LinkHalves> {
    match tls {
        None => {
            let s = tcp(addr)?;
            let r: Box<dyn Read + Send> = Box::new(s.try_clone()?);
            Ok((BufReader::new(r), Box::new(s)))
        }
        Some(t) => {
            let shared = Arc::new(Mutex::new(tls_stream(addr, t)?));
            let r: Box<dyn Read + Send> = Box::new(Half(shared.clone()));
            Ok((BufReader::new(r), Box::new(Half(shared))))
        }
    }
}

/// The time (ms) of one TLS handshake with `addr`, from the TCP connect
/// to the handshake's end as the client sees it.
pub fn handshake_ms(addr: &str, tls: &cwa_net::ClientTls) -> Result<f64> {
    let t0 = Instant::now();
    let s = tls_stream(addr, tls)?;
    let ms = t0.elapsed().as_secs_f64() * 1e3;
    drop(s);
    Ok(ms)
}
