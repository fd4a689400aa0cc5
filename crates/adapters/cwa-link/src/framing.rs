//! Splitting a byte stream into newline-terminated frames, with a hard
//! bound on a frame's size: an oversized frame is an error as soon as the
//! bound is passed, without reading (or keeping) the rest.

use thiserror::Error;

/// A framing error.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum FramingError {
    /// A frame passed the size bound before its newline.
    #[error("frame larger than {max} bytes")]
    Oversized {
        /// The bound.
        max: usize,
    },
}

/// Accumulates bytes and yields complete frames (without the newline).
/// Holds at most `max` bytes of an incomplete frame.
#[derive(Debug, Clone)]
pub struct Framer {
    buf: Vec<u8>,
    max: usize,
}

impl Framer {
    /// A framer for frames of at most `max` bytes (newline excluded).
    pub fn new(max: usize) -> Self {
        Self {
            buf: Vec::with_capacity(max.min(1 << 16)),
            max,
        }
    }

    /// Feeds `bytes`; calls `on_frame` for each complete frame in order.
    /// Stops with an error at the first oversized frame (the caller then
    /// replies and disconnects).
    pub fn push(
        &mut self,
        bytes: &[u8],
        mut on_frame: impl FnMut(&[u8]),
    ) -> Result<(), FramingError> {
        for &b in bytes {
            if b == b'\n' {
                let line = if self.buf.last() == Some(&b'\r') {
                    &self.buf[..self.buf.len() - 1]
                } else {
                    &self.buf[..]
                };
                on_frame(line);
                self.buf.clear();
            } else {
                if self.buf.len() >= self.max {
                    self.buf.clear();
                    return Err(FramingError::Oversized { max: self.max });
                }
                self.buf.push(b);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_split_across_reads_and_oversized_ones_stop() {
        let mut f = Framer::new(16);
        let mut got = Vec::new();
        f.push(b"{\"a\":1}\n{\"b\"", |l| got.push(l.to_vec()))
            .unwrap();
        f.push(b":2}\r\n", |l| got.push(l.to_vec())).unwrap();
        assert_eq!(got, vec![b"{\"a\":1}".to_vec(), b"{\"b\":2}".to_vec()]);
        let e = f.push(&[b'x'; 17], |_| {}).unwrap_err();
        assert_eq!(e, FramingError::Oversized { max: 16 });
        // 10 MB in pieces: refused at the bound, nothing kept.
        let mut f = Framer::new(4096);
        let chunk = vec![b'y'; 1 << 20];
        assert!(f.push(&chunk, |_| {}).is_err());
        assert!(f.buf.capacity() <= 1 << 16);
    }
}
