//! `cwa recording recover`: a finished, indexed recording written from an
//! unfinished or damaged one, with what could not be kept said.
//!
//! The input's top-level records are read up to the first that does not
//! fit in the file ([`integrity`]'s walk, the same as every reader's);
//! each chunk's CRC is checked and a chunk that disagrees is left out,
//! its bytes and its messages' times reported; the metadata, schemas,
//! channels and messages of the rest are written into a new file by the
//! recorder's own writer (chunks with CRCs, summary, index), atomically.

use super::integrity::{self, Ending};
use super::{bad_file, io_err, mcap_err};
use crate::error::SimError;
use mcap::records::Record;
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::Path;
use std::sync::Arc;

/// A chunk left out: its bytes in the input and its messages' times.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LostChunk {
    /// Its bytes in the input file.
    pub bytes: Range<u64>,
    /// The log times of its messages, ns (first and last).
    pub log_time_ns: (u64, u64),
}

/// What [`recover`] kept and left out.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Recovered {
    /// How the input ended.
    pub ending: Ending,
    /// Messages written.
    pub messages: u64,
    /// The last message's log time, ns (0: none).
    pub last_log_time_ns: u64,
    /// Chunks whose CRC disagreed, left out.
    pub lost_chunks: Vec<LostChunk>,
    /// Bytes at the end of the input that hold no whole record.
    pub tail_bytes: u64,
}

impl std::fmt::Display for Recovered {
    /// What `cwa recording recover` prints: the messages kept, up to when,
    /// and each part left out.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "recovered {} messages, up to t = {:.3} s",
            self.messages,
            self.last_log_time_ns as f64 * 1e-9
        )?;
        match self.ending {
            Ending::Finished => write!(f, " (the recording was finished)")?,
            Ending::Unfinished { .. } => write!(f, " (the recording was unfinished)")?,
        }
        for c in &self.lost_chunks {
            write!(
                f,
                "\nleft out: the chunk at bytes {} to {} (t = {:.3} to {:.3} s): its CRC disagrees",
                c.bytes.start,
                c.bytes.end,
                c.log_time_ns.0 as f64 * 1e-9,
                c.log_time_ns.1 as f64 * 1e-9
            )?;
        }
        if self.tail_bytes > 0 {
            write!(
                f,
                "\nleft out: the last {} bytes, which hold no whole record",
                self.tail_bytes
            )?;
        }
        Ok(())
    }
}

/// A schema's name, encoding and data; a channel's topic, encodings and
/// schema.
type SchemaOf = (String, String, Vec<u8>);

/// What is read from the input, in order, to write again.
#[derive(Default)]
struct Gathered {
    metadata: Vec<mcap::records::Metadata>,
    schemas: BTreeMap<u16, SchemaOf>,
    channels: BTreeMap<u16, Arc<mcap::records::Channel>>,
    messages: Vec<(mcap::records::MessageHeader, Vec<u8>)>,
    lost: Vec<LostChunk>,
}

impl Gathered {
    fn take(&mut self, rec: Record<'_>) {
        match rec {
            Record::Metadata(m) => self.metadata.push(m),
            Record::Schema { header, data } => {
                self.schemas
                    .insert(header.id, (header.name, header.encoding, data.into_owned()));
            }
            Record::Channel(c) => {
                self.channels.insert(c.id, Arc::new(c));
            }
            Record::Message { header, data } => self.messages.push((header, data.into_owned())),
            _ => {}
        }
    }

    /// A chunk's records, if its CRC agrees; else it is noted as lost.
    fn chunk(
        &mut self,
        header: mcap::records::ChunkHeader,
        data: Cow<'_, [u8]>,
        at: Range<usize>,
    ) -> Result<(), mcap::McapError> {
        let crc_ok = header.uncompressed_crc == 0
            || !header.compression.is_empty()
            || crc32fast::hash(&data) == header.uncompressed_crc;
        if !crc_ok {
            self.lost.push(LostChunk {
                bytes: at.start as u64..at.end as u64,
                log_time_ns: (header.message_start_time, header.message_end_time),
            });
            return Ok(());
        }
        for rec in mcap::read::ChunkReader::new(header, &data)? {
            self.take(rec?);
        }
        Ok(())
    }
}

/// Writes a finished copy of the recording `input` to `output` (see the
/// module's docs): every message of every chunk whose CRC agrees, up to
/// the last whole record. `output` is written atomically and must not be
/// `input`. A file that is not a recording is an error naming it.
pub fn recover(input: &Path, output: &Path) -> Result<Recovered, SimError> {
    let same = std::fs::canonicalize(input).ok().zip(
        output
            .parent()
            .and_then(|d| {
                std::fs::canonicalize(if d.as_os_str().is_empty() {
                    Path::new(".")
                } else {
                    d
                })
                .ok()
            })
            .zip(output.file_name())
            .map(|(d, n)| d.join(n)),
    );
    if same.is_some_and(|(a, b)| a == b) {
        return Err(bad_file(output)(
            "is the recording itself: write the copy elsewhere".into(),
        ));
    }
    let bytes = std::fs::read(input).map_err(io_err(input))?;
    let ending = integrity::check(&bytes).unwrap_or(Ending::Unfinished {
        complete_bytes: integrity::whole_records_end(&bytes) as u64,
        file_bytes: bytes.len() as u64,
    });
    let end = match &ending {
        Ending::Finished => bytes.len(),
        Ending::Unfinished { complete_bytes, .. } => *complete_bytes as usize,
    };
    let g = gather(input, &bytes[..end])?;
    if !g.metadata.iter().any(|m| m.name == "cwa-session") {
        return Err(bad_file(input)(
            "no cwa-session metadata: not a CWA recording".into(),
        ));
    }
    let (messages, last) = write(output, &g)?;
    Ok(Recovered {
        tail_bytes: (bytes.len() - end) as u64,
        ending,
        messages,
        last_log_time_ns: last,
        lost_chunks: g.lost,
    })
}

/// The records of `bytes` (whole records only, the closing magic not
/// needed), chunks checked.
fn gather(input: &Path, bytes: &[u8]) -> Result<Gathered, SimError> {
    let mut g = Gathered::default();
    let options = enumset::EnumSet::from(mcap::read::Options::IgnoreEndMagic);
    let mut at = integrity::MAGIC.len();
    for rec in
        mcap::read::LinearReader::new_with_options(bytes, options).map_err(mcap_err(input))?
    {
        let rec = rec.map_err(mcap_err(input))?;
        let len = integrity::record_len(bytes, at);
        let range = at..at + len;
        at += len;
        match rec {
            Record::Chunk { header, data } => {
                g.chunk(header, data, range).map_err(mcap_err(input))?
            }
            Record::DataEnd(_) | Record::Footer(_) => break,
            other => g.take(other),
        }
    }
    Ok(g)
}

/// `g` written to `output` as the recorder writes (its writer: chunks with
/// CRCs, summary, index), atomically. The messages written and the last
/// one's log time.
fn write(output: &Path, g: &Gathered) -> Result<(u64, u64), SimError> {
    let (file, tmp) = cwa_scenario::files::temp_file_beside(output)?;
    let result = (|| {
        let mut w = super::writer(output, std::io::BufWriter::new(file))?;
        for m in &g.metadata {
            w.write_metadata(m).map_err(mcap_err(output))?;
        }
        let mut ids: BTreeMap<u16, u16> = BTreeMap::new();
        for (id, c) in &g.channels {
            let schema = match g.schemas.get(&c.schema_id) {
                Some((name, enc, data)) => {
                    w.add_schema(name, enc, data).map_err(mcap_err(output))?
                }
                None => 0,
            };
            let new = w
                .add_channel(schema, &c.topic, &c.message_encoding, &c.metadata)
                .map_err(mcap_err(output))?;
            ids.insert(*id, new);
        }
        let (mut n, mut last) = (0u64, 0u64);
        for (header, data) in &g.messages {
            let Some(id) = ids.get(&header.channel_id) else {
                continue;
            };
            let h = mcap::records::MessageHeader {
                channel_id: *id,
                ..*header
            };
            w.write_to_known_channel(&h, data)
                .map_err(mcap_err(output))?;
            (n, last) = (n + 1, header.log_time);
        }
        w.finish().map_err(mcap_err(output))?;
        Ok((n, last))
    })();
    match result {
        Ok(r) => {
            cwa_scenario::files::commit_temp(&tmp, output)?;
            Ok(r)
        }
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}
