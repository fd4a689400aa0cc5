//! `traces.parquet`: every trial's trace in one columnar file (Apache
//! Parquet, zstd-compressed), ONE ROW GROUP PER TRIAL in plan order
//! (subject by subject, each in its order).
//!
//! Columns: the key `subject` (INT32), `condition` (UTF-8 string),
//! `trial` (INT32), then the trace's columns named and ordered as in
//! [`cwa_sim::TRACE_HEADER`] (units in the names: `t_s`, `x_m`, …):
//! numbers as DOUBLE (NaN where the CSV trace has an empty cell: no
//! obstacle, no line, the left wheel at rest), flags as BOOLEAN, `mode`
//! and `status` as UTF-8 strings, `singular_case` as INT32.
//!
//! Each trial is encoded on its own ([`encode_trial`], in parallel, on any
//! thread) into a one-row-group Parquet buffer; [`TracesWriter`] splices
//! those row groups' column chunks byte for byte into the file in the
//! order it is fed. The file's bytes therefore depend only on the trials
//! and their order, never on the threads; and a tool can rewrite a file
//! from its row groups ([`TracesReader::row_group`] then
//! [`TracesWriter::append_row_group`]) and get the same bytes.
//!
//! Read it in one line: `pandas.read_parquet("DIR/traces.parquet")` or
//! `polars.read_parquet("DIR/traces.parquet")`.

use crate::error::ExperimentError;
use bytes::Bytes;
use cwa_sim::TraceRow;
use parquet::basic::{Compression, Encoding, ZstdLevel};
use parquet::column::writer::ColumnCloseResult;
use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int32Type};
use parquet::file::metadata::{ColumnChunkMetaData, ParquetMetaData};
use parquet::file::properties::{EnabledStatistics, WriterProperties, WriterVersion};
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::parser::parse_message_type;
use parquet::schema::types::{ColumnPath, Type};
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The schema of `traces.parquet` (Parquet message syntax).
pub const TRACES_SCHEMA: &str = "message trace {
  REQUIRED INT32 subject;
  REQUIRED BYTE_ARRAY condition (UTF8);
  REQUIRED INT32 trial;
  REQUIRED DOUBLE t_s;
  REQUIRED DOUBLE x_m;
  REQUIRED DOUBLE y_m;
  REQUIRED DOUBLE heading_rad;
  REQUIRED DOUBLE v_mps;
  REQUIRED DOUBLE omega_radps;
  REQUIRED DOUBLE s_d_m;
  REQUIRED DOUBLE lateral_error_m;
  REQUIRED DOUBLE lambda;
  REQUIRED DOUBLE fx;
  REQUIRED DOUBLE fy;
  REQUIRED BYTE_ARRAY mode (UTF8);
  REQUIRED BOOLEAN singular;
  REQUIRED BOOLEAN saturated;
  REQUIRED BOOLEAN limited;
  REQUIRED DOUBLE delta_theta_rad;
  REQUIRED DOUBLE curvature_per_m;
  REQUIRED BYTE_ARRAY status (UTF8);
  REQUIRED BOOLEAN reset;
  REQUIRED DOUBLE min_clearance_m;
  REQUIRED BOOLEAN collided;
  REQUIRED DOUBLE f_ob_x;
  REQUIRED DOUBLE f_ob_y;
  REQUIRED DOUBLE f_fb_x;
  REQUIRED DOUBLE f_fb_y;
  REQUIRED DOUBLE front_to_target_m;
  REQUIRED INT32 singular_case;
  REQUIRED BOOLEAN danger;
  REQUIRED DOUBLE left_mps;
  REQUIRED DOUBLE right_mps;
  REQUIRED DOUBLE velocity_ratio;
  REQUIRED BOOLEAN wheel_limited;
  REQUIRED DOUBLE error_norm_m;
}";

/// Which trial a row group holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TrialKey {
    /// The subject, from 1.
    pub subject: u32,
    /// The condition's name.
    pub condition: String,
    /// The trial's number in its condition, from 1.
    pub trial: u32,
}

/// One column's values.
#[derive(Debug, Clone, PartialEq)]
pub enum ColumnValues {
    /// DOUBLE.
    F64(Vec<f64>),
    /// BOOLEAN.
    Bool(Vec<bool>),
    /// INT32.
    I32(Vec<i32>),
    /// UTF-8 strings.
    Str(Vec<String>),
}

/// A trial's trace held column by column, fed a row at a time (the
/// trace's columns only; the key is added by [`encode_trial`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TraceColumns {
    f64s: Vec<Vec<f64>>,
    bools: Vec<Vec<bool>>,
    modes: Vec<&'static str>,
    statuses: Vec<&'static str>,
    singular_case: Vec<i32>,
}

/// The DOUBLE columns (see [`TraceColumns::push`] for their order).
const F64_COLUMNS: usize = 23;
/// The BOOLEAN columns.
const BOOL_COLUMNS: usize = 7;

impl TraceColumns {
    /// Room for `rows` rows.
    pub fn with_capacity(rows: usize) -> Self {
        Self {
            f64s: (0..F64_COLUMNS).map(|_| Vec::with_capacity(rows)).collect(),
            bools: (0..BOOL_COLUMNS)
                .map(|_| Vec::with_capacity(rows))
                .collect(),
            modes: Vec::with_capacity(rows),
            statuses: Vec::with_capacity(rows),
            singular_case: Vec::with_capacity(rows),
        }
    }

    /// The rows held.
    pub fn len(&self) -> usize {
        self.modes.len()
    }

    /// Whether no row is held.
    pub fn is_empty(&self) -> bool {
        self.modes.is_empty()
    }

    /// Appends one row.
    pub fn push(&mut self, r: &TraceRow) {
        if self.f64s.is_empty() {
            *self = Self::with_capacity(1024);
        }
        let f = [
            r.t_s,
            r.x_m,
            r.y_m,
            r.heading_rad,
            r.v_mps,
            r.omega_radps,
            r.s_d_m,
            r.lateral_error_m,
            r.lambda,
            r.fx,
            r.fy,
            r.delta_theta_rad,
            r.curvature_per_m,
            r.min_clearance_m,
            r.f_ob_in_chair[0],
            r.f_ob_in_chair[1],
            r.f_fb_in_chair[0],
            r.f_fb_in_chair[1],
            r.front_to_target_m,
            r.left_mps,
            r.right_mps,
            r.velocity_ratio,
            r.error_norm_m,
        ];
        for (c, v) in self.f64s.iter_mut().zip(f) {
            c.push(v);
        }
        let b = [
            r.singular,
            r.saturated,
            r.limited,
            r.reset,
            r.collided,
            r.danger,
            r.wheel_limited,
        ];
        for (c, v) in self.bools.iter_mut().zip(b) {
            c.push(v);
        }
        self.modes.push(r.mode.as_str());
        self.statuses.push(r.status.as_str());
        self.singular_case.push(i32::from(r.singular_case));
    }
}

/// Where each schema column (after the key) comes from in [`TraceColumns`].
#[derive(Clone, Copy)]
enum Source {
    F(usize),
    B(usize),
    Mode,
    Status,
    Case,
}

/// The trace's columns in schema order.
const SOURCES: [Source; 33] = {
    use Source::{Case, Mode, Status, B, F};
    [
        F(0),
        F(1),
        F(2),
        F(3),
        F(4),
        F(5),
        F(6),
        F(7),
        F(8),
        F(9),
        F(10),
        Mode,
        B(0),
        B(1),
        B(2),
        F(11),
        F(12),
        Status,
        B(3),
        F(13),
        B(4),
        F(14),
        F(15),
        F(16),
        F(17),
        F(18),
        Case,
        B(5),
        F(19),
        F(20),
        F(21),
        B(6),
        F(22),
    ]
};

fn perr(file: &Path, e: impl std::fmt::Display) -> ExperimentError {
    ExperimentError::Data {
        file: file.display().to_string(),
        line: 0,
        message: format!("parquet: {e}"),
    }
}

fn schema() -> Result<Arc<Type>, ExperimentError> {
    parse_message_type(TRACES_SCHEMA)
        .map(Arc::new)
        .map_err(|e| perr(Path::new("traces.parquet"), e))
}

/// The writer's settings: zstd level 1, no page statistics (chunk
/// statistics only: a row group can be spliced as it is), the DOUBLE
/// columns BYTE_STREAM_SPLIT without a dictionary (lossless; zstd finds
/// the slowly changing sign, exponent and high mantissa bytes of a smooth
/// trace), dictionaries for the key, strings and small integers, one row
/// group per trial.
fn properties() -> Result<Arc<WriterProperties>, ExperimentError> {
    let level = ZstdLevel::try_new(1).map_err(|e| perr(Path::new("traces.parquet"), e))?;
    let schema = schema()?;
    let mut b = WriterProperties::builder()
        .set_writer_version(WriterVersion::PARQUET_1_0)
        .set_compression(Compression::ZSTD(level))
        .set_statistics_enabled(EnabledStatistics::Chunk)
        .set_max_row_group_row_count(Some(usize::MAX))
        .set_created_by(format!("cwa {}", env!("CARGO_PKG_VERSION")));
    for f in schema.get_fields() {
        if f.get_physical_type() == parquet::basic::Type::DOUBLE {
            let c = ColumnPath::from(f.name());
            b = b
                .set_column_dictionary_enabled(c.clone(), false)
                .set_column_encoding(c, Encoding::BYTE_STREAM_SPLIT);
        }
    }
    Ok(Arc::new(b.build()))
}

/// Encodes one trial (its key and its rows) as a one-row-group Parquet
/// buffer, for [`TracesWriter::append_encoded`]. Pure: the same trial gives
/// the same bytes on any thread.
pub fn encode_trial(key: &TrialKey, cols: &TraceColumns) -> Result<Bytes, ExperimentError> {
    let here = Path::new("traces.parquet");
    let e = |x: parquet::errors::ParquetError| perr(here, x);
    let n = cols.len();
    let mut w = SerializedFileWriter::new(Vec::<u8>::new(), schema()?, properties()?).map_err(e)?;
    let mut rg = w.next_row_group().map_err(e)?;
    let subject = i32::try_from(key.subject).unwrap_or(i32::MAX);
    let trial = i32::try_from(key.trial).unwrap_or(i32::MAX);
    let cond = ByteArray::from(key.condition.as_str());
    let mut i = 0usize;
    while let Some(mut col) = rg.next_column().map_err(e)? {
        match i {
            0 => col
                .typed::<Int32Type>()
                .write_batch(&vec![subject; n], None, None),
            1 => col
                .typed::<ByteArrayType>()
                .write_batch(&vec![cond.clone(); n], None, None),
            2 => col
                .typed::<Int32Type>()
                .write_batch(&vec![trial; n], None, None),
            _ => match SOURCES.get(i - 3) {
                Some(Source::F(k)) => {
                    col.typed::<DoubleType>()
                        .write_batch(&cols.f64s[*k], None, None)
                }
                Some(Source::B(k)) => {
                    col.typed::<BoolType>()
                        .write_batch(&cols.bools[*k], None, None)
                }
                Some(Source::Case) => {
                    col.typed::<Int32Type>()
                        .write_batch(&cols.singular_case, None, None)
                }
                Some(Source::Mode) => {
                    col.typed::<ByteArrayType>()
                        .write_batch(&strings(&cols.modes), None, None)
                }
                Some(Source::Status) => {
                    col.typed::<ByteArrayType>()
                        .write_batch(&strings(&cols.statuses), None, None)
                }
                None => Ok(0),
            },
        }
        .map_err(e)?;
        col.close().map_err(e)?;
        i += 1;
    }
    rg.close().map_err(e)?;
    let buf = w.into_inner().map_err(e)?;
    Ok(Bytes::from(buf))
}

fn strings(v: &[&'static str]) -> Vec<ByteArray> {
    v.iter().map(|s| ByteArray::from(*s)).collect()
}

/// One row group's raw content: its column chunks' metadata and the
/// buffer they point into (offsets are the buffer's).
#[derive(Debug, Clone)]
pub struct RawRowGroup {
    /// The bytes the chunks' offsets refer to.
    pub bytes: Bytes,
    /// The column chunks, in schema order.
    pub columns: Vec<ColumnChunkMetaData>,
    /// Its rows.
    pub rows: u64,
}

fn raw_of(bytes: Bytes, meta: &ParquetMetaData, i: usize) -> RawRowGroup {
    let rg = meta.row_group(i);
    RawRowGroup {
        bytes,
        columns: rg.columns().to_vec(),
        rows: u64::try_from(rg.num_rows()).unwrap_or(0),
    }
}

/// Writes `traces.parquet`: fed trial by trial in plan order.
pub struct TracesWriter {
    path: PathBuf,
    inner: SerializedFileWriter<std::io::BufWriter<File>>,
}

impl TracesWriter {
    /// Creates (truncates) the file at `path`.
    pub fn create(path: &Path) -> Result<Self, ExperimentError> {
        let f = File::create(path).map_err(crate::error::io_err(path))?;
        let inner = SerializedFileWriter::new(
            std::io::BufWriter::with_capacity(1 << 20, f),
            schema()?,
            properties()?,
        )
        .map_err(|e| perr(path, e))?;
        Ok(Self {
            path: path.to_path_buf(),
            inner,
        })
    }

    /// Appends the row group of one trial encoded by [`encode_trial`].
    pub fn append_encoded(&mut self, trial: Bytes) -> Result<(), ExperimentError> {
        let meta = parquet::file::metadata::ParquetMetaDataReader::new()
            .parse_and_finish(&trial)
            .map_err(|e| perr(&self.path, e))?;
        self.append_row_group(&raw_of(trial, &meta, 0))
    }

    /// Appends a row group's raw content (from [`TracesReader::row_group`]
    /// or [`encode_trial`]) byte for byte.
    pub fn append_row_group(&mut self, raw: &RawRowGroup) -> Result<(), ExperimentError> {
        let path = self.path.clone();
        let e = |x: parquet::errors::ParquetError| perr(&path, x);
        let mut rg = self.inner.next_row_group().map_err(e)?;
        for c in &raw.columns {
            let close = ColumnCloseResult {
                bytes_written: u64::try_from(c.compressed_size()).unwrap_or(0),
                rows_written: raw.rows,
                metadata: c.clone(),
                bloom_filter: None,
                column_index: None,
                offset_index: None,
            };
            rg.append_column(&raw.bytes, close).map_err(e)?;
        }
        rg.close().map_err(e)?;
        Ok(())
    }

    /// Writes the footer and closes the file.
    pub fn finish(self) -> Result<(), ExperimentError> {
        let path = self.path;
        let w = self.inner.into_inner().map_err(|e| perr(&path, e))?;
        let f = w
            .into_inner()
            .map_err(|e| crate::error::io_err(&path)(e.into_error()))?;
        f.sync_all().map_err(crate::error::io_err(&path))?;
        Ok(())
    }
}

/// Reads `traces.parquet`: its row groups (one per trial) by number.
pub struct TracesReader {
    path: PathBuf,
    bytes: Bytes,
    reader: SerializedFileReader<Bytes>,
}

impl TracesReader {
    /// Opens the file at `path` (read whole into memory).
    pub fn open(path: &Path) -> Result<Self, ExperimentError> {
        let bytes = Bytes::from(std::fs::read(path).map_err(crate::error::io_err(path))?);
        let reader = SerializedFileReader::new(bytes.clone()).map_err(|e| perr(path, e))?;
        Ok(Self {
            path: path.to_path_buf(),
            bytes,
            reader,
        })
    }

    /// The number of row groups (trials).
    pub fn row_groups(&self) -> usize {
        self.reader.metadata().num_row_groups()
    }

    /// Row group `i`'s raw content, for [`TracesWriter::append_row_group`].
    pub fn row_group(&self, i: usize) -> RawRowGroup {
        raw_of(self.bytes.clone(), self.reader.metadata(), i)
    }

    /// Row group `i`'s key (its first row's `subject`, `condition` and
    /// `trial`: the key columns only are read).
    pub fn key(&self, i: usize) -> Result<TrialKey, ExperimentError> {
        use parquet::column::reader::ColumnReader;
        let path = &self.path;
        let bad = |m: String| perr(path, format!("row group {i}: {m}"));
        let e = |x: parquet::errors::ParquetError| bad(x.to_string());
        let rg = self.reader.get_row_group(i).map_err(e)?;
        let int = |c: usize| -> Result<u32, ExperimentError> {
            let mut v = Vec::with_capacity(1);
            match rg.get_column_reader(c).map_err(e)? {
                ColumnReader::Int32ColumnReader(mut r) => {
                    r.read_records(1, None, None, &mut v).map_err(e)?;
                }
                _ => return Err(bad(format!("column {c} is not INT32"))),
            }
            v.first()
                .and_then(|x: &i32| u32::try_from(*x).ok())
                .ok_or_else(|| bad(format!("column {c}: no whole number ≥ 0")))
        };
        let mut names: Vec<ByteArray> = Vec::with_capacity(1);
        match rg.get_column_reader(1).map_err(e)? {
            ColumnReader::ByteArrayColumnReader(mut r) => {
                r.read_records(1, None, None, &mut names).map_err(e)?;
            }
            _ => return Err(bad("condition is not a string".into())),
        }
        let condition = names
            .first()
            .map(|b| String::from_utf8_lossy(b.data()).into_owned())
            .ok_or_else(|| bad("no condition".into()))?;
        Ok(TrialKey {
            subject: int(0)?,
            condition,
            trial: int(2)?,
        })
    }

    /// Row group `i`'s key and columns by name (schema order; the key's
    /// columns included). Errors name the file and the row group.
    pub fn trial(
        &self,
        i: usize,
    ) -> Result<(TrialKey, Vec<(String, ColumnValues)>), ExperimentError> {
        use parquet::column::reader::ColumnReader;
        let path = &self.path;
        let e = |x: parquet::errors::ParquetError| perr(path, format!("row group {i}: {x}"));
        let rg = self.reader.get_row_group(i).map_err(e)?;
        let meta = self.reader.metadata().row_group(i);
        let n = usize::try_from(meta.num_rows()).unwrap_or(0);
        let mut out = Vec::new();
        for c in 0..meta.num_columns() {
            let name = meta.column(c).column_descr().name().to_string();
            let values = match rg.get_column_reader(c).map_err(e)? {
                ColumnReader::DoubleColumnReader(mut r) => {
                    let mut v = Vec::with_capacity(n);
                    r.read_records(n, None, None, &mut v).map_err(e)?;
                    ColumnValues::F64(v)
                }
                ColumnReader::BoolColumnReader(mut r) => {
                    let mut v = Vec::with_capacity(n);
                    r.read_records(n, None, None, &mut v).map_err(e)?;
                    ColumnValues::Bool(v)
                }
                ColumnReader::Int32ColumnReader(mut r) => {
                    let mut v = Vec::with_capacity(n);
                    r.read_records(n, None, None, &mut v).map_err(e)?;
                    ColumnValues::I32(v)
                }
                ColumnReader::ByteArrayColumnReader(mut r) => {
                    let mut v: Vec<ByteArray> = Vec::with_capacity(n);
                    r.read_records(n, None, None, &mut v).map_err(e)?;
                    ColumnValues::Str(
                        v.iter()
                            .map(|b| String::from_utf8_lossy(b.data()).into_owned())
                            .collect(),
                    )
                }
                _ => {
                    return Err(perr(
                        path,
                        format!("row group {i}: column {name}: unexpected type"),
                    ))
                }
            };
            out.push((name, values));
        }
        let int = |name: &str| -> Option<u32> {
            out.iter()
                .find(|(n, _)| n == name)
                .and_then(|(_, v)| match v {
                    ColumnValues::I32(v) => v.first().and_then(|x| u32::try_from(*x).ok()),
                    _ => None,
                })
        };
        let condition = out
            .iter()
            .find(|(n, _)| n == "condition")
            .and_then(|(_, v)| match v {
                ColumnValues::Str(v) => v.first().cloned(),
                _ => None,
            });
        let (Some(subject), Some(trial), Some(condition)) =
            (int("subject"), int("trial"), condition)
        else {
            return Err(perr(
                path,
                format!("row group {i}: no subject, condition or trial"),
            ));
        };
        Ok((
            TrialKey {
                subject,
                condition,
                trial,
            },
            out,
        ))
    }

    /// The `x_m`, `y_m` columns and the headings of row group `i`.
    pub fn poses(
        &self,
        i: usize,
    ) -> Result<(TrialKey, cwa_sim::trace_reader::TracePoses), ExperimentError> {
        let (key, cols) = self.trial(i)?;
        let f = |name: &str| {
            cols.iter()
                .find(|(n, _)| n == name)
                .and_then(|(_, v)| match v {
                    ColumnValues::F64(v) => Some(v.clone()),
                    _ => None,
                })
        };
        let (Some(x), Some(y), Some(h)) = (f("x_m"), f("y_m"), f("heading_rad")) else {
            return Err(perr(
                &self.path,
                format!("row group {i}: no x_m, y_m or heading_rad"),
            ));
        };
        Ok((
            key,
            cwa_sim::trace_reader::TracePoses {
                xy: x.iter().zip(&y).map(|(a, b)| [*a, *b]).collect(),
                heading_rad: h,
            },
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_schema_holds_the_key_then_the_trace_header_in_order() {
        let s = schema().unwrap();
        let names: Vec<&str> = s.get_fields().iter().map(|f| f.name()).collect();
        assert_eq!(names[..3], ["subject", "condition", "trial"]);
        assert_eq!(names[3..].join(","), cwa_sim::TRACE_HEADER);
        assert_eq!(SOURCES.len(), names.len() - 3);
    }
}
