//! A recording's bytes checked before any record of it is trusted: where
//! its complete records end, whether it was finished, and every checksum
//! it carries.
//!
//! The recorder closes a chunk at least every [`super::FLUSH_EVERY`] and
//! hands it to the OS, so a killed process leaves a file whose records
//! are whole up to the chunk it was filling (its length still the
//! placeholder the writer patches when it closes it). A finished file
//! ends with the summary, the footer and the closing magic.
//!
//! The checks ([`check`]): the opening magic; each top-level record's
//! length within the file; each chunk's CRC over its records; for a
//! finished file the data-end record's CRC over the data section (magic
//! included) and the footer's CRC over the summary section (the message
//! reader checks the chunks' CRCs again, `ValidateChunkCrcs`). A CRC
//! that disagrees, or is missing (0: this recorder always computes
//! them), or a finished file whose records stop short of its footer, is
//! damage, and the file is refused.

use std::collections::BTreeMap;
use std::ops::Range;

/// The MCAP magic, at both ends of a finished file.
pub(crate) const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";
const OP_FOOTER: u8 = 0x02;
const OP_MESSAGE: u8 = 0x05;
const OP_CHUNK: u8 = 0x06;
const OP_MESSAGE_INDEX: u8 = 0x07;
const OP_DATA_END: u8 = 0x0F;
/// A record's opcode and length.
const RECORD_HEAD: usize = 9;

/// How a recording ends.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Ending {
    /// Finished: the summary, the footer and the closing magic, every CRC
    /// in agreement.
    Finished,
    /// Not finished (the process was killed, or the disk filled): the
    /// records are whole up to `complete_bytes`; the rest of the file, a
    /// chunk being filled, is not read.
    Unfinished {
        /// The bytes of whole records, from the start of the file.
        complete_bytes: u64,
        /// The file's size.
        file_bytes: u64,
    },
}

/// What is wrong with a recording's bytes: a sentence for the error.
pub(crate) type Damage = String;

/// The top-level records of `bytes` after the opening magic, as opcodes
/// and offset ranges, up to the first that does not fit in the file (or
/// the footer), and the offset where they end.
fn records(bytes: &[u8]) -> (Vec<(u8, Range<usize>)>, usize) {
    let mut out = Vec::new();
    let mut at = MAGIC.len();
    while bytes.len() - at >= RECORD_HEAD {
        let op = bytes[at];
        let mut len = [0u8; 8];
        len.copy_from_slice(&bytes[at + 1..at + RECORD_HEAD]);
        let len = u64::from_le_bytes(len);
        let room = (bytes.len() - at - RECORD_HEAD) as u64;
        if len > room {
            break;
        }
        let end = at + RECORD_HEAD + len as usize;
        out.push((op, at..end));
        at = end;
        if op == OP_FOOTER {
            break;
        }
    }
    (out, at)
}

/// Where the whole records of `bytes` end: the offset after the last
/// top-level record that fits in the file (the opening magic's end if
/// none does).
pub(crate) fn whole_records_end(bytes: &[u8]) -> usize {
    if bytes.len() < MAGIC.len() {
        return 0;
    }
    records(bytes).1
}

/// The length, opcode and length field included, of the top-level record
/// at `at` (0 past the end).
pub(crate) fn record_len(bytes: &[u8], at: usize) -> usize {
    u64_at(bytes, at + 1).map_or(0, |len| RECORD_HEAD.saturating_add(len as usize))
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?))
}

fn u64_at(b: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_le_bytes(b.get(at..at + 8)?.try_into().ok()?))
}

/// Checks `bytes` (see the module's docs): how the file ends, or the
/// damage found. The chunks' own CRCs are checked as they are read.
pub(crate) fn check(bytes: &[u8]) -> Result<Ending, Damage> {
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err("does not start with the MCAP magic: not a recording".into());
    }
    let (recs, end) = records(bytes);
    check_records(bytes, &recs)?;
    let footer = recs.last().filter(|(op, _)| *op == OP_FOOTER);
    let finished_tail = bytes.len() >= MAGIC.len() && &bytes[bytes.len() - MAGIC.len()..] == MAGIC;
    let Some((_, footer)) = footer else {
        if finished_tail && bytes.len() > 2 * MAGIC.len() {
            return Err(format!(
                "its records stop at byte {end} of {}, short of its footer: damaged",
                bytes.len()
            ));
        }
        check_tail(bytes, end, recs.iter().any(|(op, _)| *op == OP_CHUNK))?;
        return Ok(Ending::Unfinished {
            complete_bytes: end as u64,
            file_bytes: bytes.len() as u64,
        });
    };
    if bytes.len() < footer.end + MAGIC.len() {
        // Killed while it wrote its closing magic: all but that is whole.
        return Ok(Ending::Unfinished {
            complete_bytes: footer.start as u64,
            file_bytes: bytes.len() as u64,
        });
    }
    if bytes.len() != footer.end + MAGIC.len() || !finished_tail {
        return Err("bytes after its footer, or no closing magic: damaged".into());
    }
    check_data_end(bytes, &recs)?;
    check_summary(bytes, footer.clone())?;
    Ok(Ending::Finished)
}

/// Every whole record: none of no length; each chunk's CRC; each message
/// index against the chunk before it (its every entry a message of its
/// channel at its time and offset there).
fn check_records(bytes: &[u8], recs: &[(u8, Range<usize>)]) -> Result<(), Damage> {
    let mut messages = BTreeMap::new();
    for (op, r) in recs {
        if r.len() == RECORD_HEAD {
            return Err(format!(
                "a record of no length at byte {}: damaged",
                r.start
            ));
        }
        match *op {
            OP_CHUNK => messages = check_chunk(bytes, r.clone())?,
            OP_MESSAGE_INDEX => check_index(bytes, r.clone(), &messages)?,
            _ => {}
        }
    }
    Ok(())
}

/// Where an unfinished file's whole records end, `end`: what follows must
/// be what a killed writer leaves, a chunk being filled (its length
/// still the placeholder) or a record cut short while the writer closed
/// a chunk (its message indexes); before any chunk (the session had
/// barely begun) any record cut short.
fn check_tail(bytes: &[u8], end: usize, after_chunks: bool) -> Result<(), Damage> {
    if bytes.len() - end < RECORD_HEAD {
        return Ok(());
    }
    let placeholder = u64_at(bytes, end + 1) == Some(u64::MAX);
    match bytes[end] {
        OP_CHUNK if placeholder => Ok(()),
        OP_MESSAGE_INDEX => Ok(()),
        op if op != OP_CHUNK && !after_chunks => Ok(()),
        op => Err(format!(
            "its records stop at byte {end} of {} on a record (opcode {op:#04x}) no killed writer leaves: damaged",
            bytes.len()
        )),
    }
}

/// A message index (channel, then `(log_time, offset)` entries) checked
/// against the messages of the chunk before it.
fn check_index(
    bytes: &[u8],
    r: Range<usize>,
    messages: &BTreeMap<u64, (u16, u64)>,
) -> Result<(), Damage> {
    let body = r.start + RECORD_HEAD;
    let bad = || format!("the message index at byte {} is damaged", r.start);
    let channel = u16::from_le_bytes(
        bytes
            .get(body..body + 2)
            .ok_or_else(bad)?
            .try_into()
            .map_err(|_| bad())?,
    );
    let len = u32_at(bytes, body + 2).ok_or_else(bad)? as usize;
    if body + 6 + len != r.end || len % 16 != 0 {
        return Err(bad());
    }
    for e in (body + 6..r.end).step_by(16) {
        let (t, at) = (
            u64_at(bytes, e).ok_or_else(bad)?,
            u64_at(bytes, e + 8).ok_or_else(bad)?,
        );
        if messages.get(&at) != Some(&(channel, t)) {
            return Err(bad());
        }
    }
    Ok(())
}

/// A chunk's CRC over its records (an uncompressed chunk: this recorder
/// writes no other; a compressed one is left to the reader's own check).
/// A CRC of 0 (not computed) is refused: this recorder always computes it.
/// Its messages by offset in its records: `(channel, log_time)`.
fn check_chunk(bytes: &[u8], r: Range<usize>) -> Result<BTreeMap<u64, (u16, u64)>, Damage> {
    let body = r.start + RECORD_HEAD;
    let bad = || format!("the chunk at byte {} is damaged", r.start);
    let crc = u32_at(bytes, body + 24).ok_or_else(bad)?;
    let name_len = u32_at(bytes, body + 28).ok_or_else(bad)? as usize;
    let after_name = (body + 32).checked_add(name_len).ok_or_else(bad)?;
    let size = u64_at(bytes, after_name).ok_or_else(bad)? as usize;
    let data = after_name + 8;
    if data.checked_add(size) != Some(r.end) {
        return Err(bad());
    }
    if name_len != 0 {
        return Ok(BTreeMap::new());
    }
    let records = &bytes[data..r.end];
    if crc == 0 || crc32fast::hash(records) != crc {
        return Err(format!(
            "the CRC of the chunk at bytes {} to {} disagrees: damaged",
            r.start, r.end
        ));
    }
    let mut messages = BTreeMap::new();
    let mut at = 0usize;
    while records.len() - at >= RECORD_HEAD {
        let len = record_len(records, at);
        if len > records.len() - at {
            return Err(bad());
        }
        if records[at] == OP_MESSAGE {
            let c = at + RECORD_HEAD;
            let channel = records
                .get(c..c + 2)
                .map(|b| u16::from_le_bytes([b[0], b[1]]));
            let t = u64_at(records, c + 6);
            if let (Some(channel), Some(t)) = (channel, t) {
                messages.insert(at as u64, (channel, t));
            }
        }
        at += len;
    }
    Ok(messages)
}

/// The data-end record's CRC over every byte before it.
fn check_data_end(bytes: &[u8], recs: &[(u8, Range<usize>)]) -> Result<(), Damage> {
    let Some((_, r)) = recs.iter().find(|(op, _)| *op == OP_DATA_END) else {
        return Err("a finished recording without its data-end record: damaged".into());
    };
    let want = u32_at(bytes, r.start + RECORD_HEAD).ok_or("a short data-end record: damaged")?;
    if want == 0 || crc32fast::hash(&bytes[..r.start]) != want {
        return Err(format!(
            "the CRC of its data section (bytes 0 to {}) disagrees: damaged",
            r.start
        ));
    }
    Ok(())
}

/// The footer's CRC over the summary section and the footer's own first
/// two fields.
fn check_summary(bytes: &[u8], footer: Range<usize>) -> Result<(), Damage> {
    let body = footer.start + RECORD_HEAD;
    let short = || "a short footer: damaged".to_string();
    let summary_start = u64_at(bytes, body).ok_or_else(short)? as usize;
    let want = u32_at(bytes, body + 16).ok_or_else(short)?;
    let from = if summary_start == 0 {
        footer.start
    } else {
        summary_start
    };
    if from > body + 16 {
        return Err("its footer points past itself: damaged".into());
    }
    if crc32fast::hash(&bytes[from..body + 16]) != want {
        return Err(format!(
            "the CRC of its summary (bytes {from} to {}) disagrees: damaged",
            body + 16
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::RefCell;
    use std::io::{Cursor, Seek, SeekFrom, Write};
    use std::path::Path;
    use std::rc::Rc;

    /// The file as the OS has it: every write lands at once (no buffer),
    /// so a copy of it at any moment is what a kill would leave.
    #[derive(Clone, Default)]
    struct Disk(Rc<RefCell<Cursor<Vec<u8>>>>);

    impl Write for Disk {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            self.0.borrow_mut().write(b)
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    impl Seek for Disk {
        fn seek(&mut self, p: SeekFrom) -> std::io::Result<u64> {
            self.0.borrow_mut().seek(p)
        }
    }

    impl Disk {
        fn bytes(&self) -> Vec<u8> {
            self.0.borrow().get_ref().clone()
        }
    }

    /// A recording written by the recorder's writer, three chunks of ten
    /// messages each closed by `flush` as the recorder closes them: the
    /// file after each message (what a kill then leaves), with how many
    /// chunks were closed by then, and the finished file.
    fn writing() -> (Vec<(Vec<u8>, usize)>, Vec<u8>) {
        let disk = Disk::default();
        let mut w = super::super::writer(Path::new("t.mcap"), disk.clone()).unwrap();
        let s = w.add_schema("s", "jsonschema", b"{}").unwrap();
        let c = w.add_channel(s, "/t", "json", &Default::default()).unwrap();
        let mut snapshots = Vec::new();
        for k in 0..30u32 {
            let t = u64::from(k) * 10_000_000;
            let h = mcap::records::MessageHeader {
                channel_id: c,
                sequence: k,
                log_time: t,
                publish_time: t,
            };
            w.write_to_known_channel(&h, format!("{{\"k\":{k}}}").as_bytes())
                .unwrap();
            if k % 10 == 9 {
                w.flush().unwrap();
            }
            snapshots.push((disk.bytes(), (k as usize + 1) / 10));
        }
        w.finish().unwrap();
        (snapshots, disk.bytes())
    }

    /// The offset after the last whole chunk (with its message indexes)
    /// of the first `closed` chunks of `file`.
    fn after_chunks(file: &[u8], closed: usize) -> usize {
        let (recs, _) = records(file);
        let starts: Vec<usize> = recs
            .iter()
            .filter(|(op, _)| *op == OP_CHUNK || *op == OP_DATA_END)
            .map(|(_, r)| r.start)
            .collect();
        if closed == 0 {
            0
        } else {
            starts[closed]
        }
    }

    #[test]
    fn a_file_killed_at_any_moment_reads_to_its_last_closed_chunk() {
        let (snapshots, finished) = writing();
        assert_eq!(check(&finished), Ok(Ending::Finished));
        for (i, (bytes, closed)) in snapshots.iter().enumerate() {
            let got = check(bytes);
            let Ok(Ending::Unfinished {
                complete_bytes,
                file_bytes,
            }) = got
            else {
                panic!("killed after message {i}: {got:?}");
            };
            assert_eq!(file_bytes, bytes.len() as u64);
            assert!(
                complete_bytes as usize >= after_chunks(&finished, *closed),
                "killed after message {i}: a closed chunk lost"
            );
            // Cut anywhere after its whole records, as a kill mid-write
            // leaves it: still unfinished, the same records whole.
            for cut in (complete_bytes as usize..bytes.len()).step_by(13) {
                let got = check(&bytes[..cut]);
                assert!(
                    matches!(got, Ok(Ending::Unfinished { complete_bytes: c, .. }) if c <= complete_bytes),
                    "cut at {cut} after message {i}: {got:?}"
                );
            }
        }
    }

    #[test]
    fn a_finished_file_cut_short_or_changed_anywhere_is_refused() {
        let (_, bytes) = writing();
        for at in (0..bytes.len()).step_by(5) {
            let mut b = bytes.clone();
            b[at] ^= 0x5A;
            assert!(
                check(&b).is_err(),
                "a byte changed at {at} of {} went unseen",
                bytes.len()
            );
        }
        // A copy cut inside a closed chunk is no killed writer's: refused.
        let (recs, _) = records(&bytes);
        let (_, chunk) = recs.iter().find(|(op, _)| *op == OP_CHUNK).unwrap();
        let cut = (chunk.start + chunk.end) / 2;
        assert!(check(&bytes[..cut]).is_err());
    }
}
