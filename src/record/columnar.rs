//! Columnar time series of a run: one row per recorded sample, as CSV or Parquet, for
//! pandas, pyarrow, spreadsheets and the tools of a test lab.
//!
//! The columns, in this order (SI units, named with them):
//! - `time_s`, `crank_angle_rad` (the unwrapped crank angle theta), `rpm`;
//! - per mount, in the scene's order: `MOUNT.transmitted_m_s2` (the receiver's acceleration
//!   at the mount's bottom point along its axis) and `MOUNT.bottom_force_n` (the force in
//!   its bottom spring, compression positive, static preload included);
//! - `engine.acceleration_{x,y,z}_m_s2`, the engine's centre-of-mass acceleration, world
//!   frame;
//! - with a receiver body, `receiver.acceleration_{x,y,z}_m_s2` likewise.
//!
//! The values are those the MCAP recording's `/mounts/<name>/transmitted`,
//! `/engine/state` and `/receiver/state` channels carry, at every sample. The CSV prints
//! each number in the shortest form that reads back to the same `f64`; the Parquet file
//! holds them as `DOUBLE`, uncompressed (time series of doubles barely compress), and says
//! in its key-value metadata how the run ended (`mountsim.status`: `completed`, `failed` or
//! `interrupted`), so an interrupted run's file is kept and says so, as its MCAP does. A
//! CSV file has no place for that, so it is complete only when the run completed. Parquet
//! needs the `parquet` feature (on by default).

use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::path::{Path, PathBuf};
#[cfg(feature = "parquet")]
use std::sync::Arc;

#[cfg(feature = "parquet")]
use arrow_array::{Float64Array, RecordBatch};
#[cfg(feature = "parquet")]
use arrow_schema::{DataType, Field, Schema};
#[cfg(feature = "parquet")]
use parquet::arrow::ArrowWriter;
#[cfg(feature = "parquet")]
use parquet::file::metadata::KeyValue;
#[cfg(feature = "parquet")]
use parquet::file::properties::{EnabledStatistics, WriterProperties};

use super::{Recorder, RunInfo, RunOutcome, Sample};
use crate::error::{Error, Result};

/// How many columns [`column_names`] gives for `mounts` mounts.
pub fn column_count(mounts: usize, receiver_is_body: bool) -> usize {
    3 + 2 * mounts + if receiver_is_body { 6 } else { 3 }
}

/// CSV bytes per value, the comma or line break included: the shortest decimal that reads
/// back to the same double is 17 to 23 characters for most values (`-6.897970391862345e-2`
/// style), fewer for the time and a constant rpm. Measured 19.2 B on the 5 s standard
/// periodic run-up (16.3 MB for 50,000 rows of 17 values); 20 keeps the estimate on the
/// safe side.
pub const CSV_BYTES_PER_VALUE: f64 = 20.0;

/// The estimated size of the CSV of `rows` samples of `columns` columns, bytes (the header
/// included): a guide for refusing absurd runs, within 25 % of the real size
/// (tests/columnar.rs checks it on real runs).
pub fn estimated_csv_bytes(rows: f64, columns: usize) -> f64 {
    let header = 32.0 * columns as f64;
    header + rows * columns as f64 * CSV_BYTES_PER_VALUE
}

/// Parquet bytes beside the values: the footer's schema and per-column-chunk metadata and
/// statistics, the page headers, and the key-value metadata other than the scene's text
/// (the summary of a few mounts is about 2 kB).
const PARQUET_OVERHEAD_BYTES: f64 = 8192.0;

/// Footer bytes per column and row group (its column-chunk metadata with statistics).
const PARQUET_CHUNK_BYTES: f64 = 160.0;

/// The estimated size of the Parquet file of `rows` samples of `columns` columns whose
/// metadata holds a scene text of `scene_bytes`, bytes: 8 per value (uncompressed
/// `DOUBLE`, plain encoding) and the metadata. Within 10 % of the real size from a few
/// thousand rows up (tests/columnar.rs).
pub fn estimated_parquet_bytes(rows: f64, columns: usize, scene_bytes: usize) -> f64 {
    let row_groups = (rows / ROW_GROUP_ROWS_F64).ceil().max(1.0);
    rows * columns as f64 * 8.0
        + row_groups * columns as f64 * PARQUET_CHUNK_BYTES
        + scene_bytes as f64
        + PARQUET_OVERHEAD_BYTES
}

/// [`ROW_GROUP_ROWS`] for the estimate (also without the `parquet` feature).
const ROW_GROUP_ROWS_F64: f64 = 65536.0;

/// The column names of a run's table, from what the run declares before its first sample.
pub fn column_names(info: &RunInfo) -> Vec<String> {
    let mut names: Vec<String> = ["time_s", "crank_angle_rad", "rpm"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for m in &info.mount_names {
        names.push(format!("{m}.transmitted_m_s2"));
        names.push(format!("{m}.bottom_force_n"));
    }
    let bodies: &[&str] = if info.receiver_is_body {
        &["engine", "receiver"]
    } else {
        &["engine"]
    };
    for body in bodies {
        for axis in ["x", "y", "z"] {
            names.push(format!("{body}.acceleration_{axis}_m_s2"));
        }
    }
    names
}

/// One sample's row, in the order of [`column_names`], into `row` (cleared first).
pub fn row_of(sample: &Sample<'_>, receiver_is_body: bool, row: &mut Vec<f64>) {
    row.clear();
    row.extend([sample.time_s, sample.crank_angle_rad, sample.rpm]);
    for m in sample.mounts {
        row.extend([m.transmitted_acceleration_m_s2, m.bottom_force_n]);
    }
    row.extend(sample.engine.linear_acceleration_m_s2);
    if receiver_is_body {
        row.extend(
            sample
                .receiver
                .map(|r| r.linear_acceleration_m_s2)
                .unwrap_or([f64::NAN; 3]),
        );
    }
}

#[cfg(feature = "parquet")]
fn status_of(outcome: &RunOutcome) -> (&'static str, String) {
    match outcome {
        RunOutcome::Completed { .. } => ("completed", String::new()),
        RunOutcome::Failed { time_s, message } => {
            ("failed", format!("stopped at t = {time_s} s: {message}"))
        }
        RunOutcome::Interrupted { time_s } => ("interrupted", format!("at t = {time_s} s")),
    }
}

/// Writes the run as CSV: a header line of [`column_names`], then one line per sample.
#[derive(Debug)]
pub struct CsvRecorder {
    /// Where the bytes go (a temporary file when written through an output file).
    write_path: PathBuf,
    /// The file's name in messages.
    name: PathBuf,
    out: Option<BufWriter<File>>,
    receiver_is_body: bool,
    row: Vec<f64>,
    line: String,
    complete: bool,
}

impl CsvRecorder {
    /// A recorder writing to `write_path`, named `name` in messages.
    pub fn create_named(write_path: &Path, name: &Path) -> Result<Self> {
        let file = File::create(write_path).map_err(|e| write_error(name, e))?;
        Ok(CsvRecorder {
            write_path: write_path.to_path_buf(),
            name: name.to_path_buf(),
            out: Some(BufWriter::new(file)),
            receiver_is_body: false,
            row: Vec::new(),
            line: String::new(),
            complete: false,
        })
    }

    /// Whether the file holds the whole run: every sample written, and the run completed.
    pub fn is_complete(&self) -> bool {
        self.complete
    }

    /// The path written to.
    pub fn path(&self) -> &Path {
        &self.write_path
    }

    fn write_line(&mut self) -> Result<()> {
        self.line.push('\n');
        let Some(out) = self.out.as_mut() else {
            return Ok(());
        };
        if let Err(e) = out.write_all(self.line.as_bytes()) {
            self.out = None;
            return Err(write_error(&self.name, e));
        }
        Ok(())
    }
}

impl Recorder for CsvRecorder {
    fn start(&mut self, info: &RunInfo) -> Result<()> {
        self.receiver_is_body = info.receiver_is_body;
        self.line.clear();
        for (i, name) in column_names(info).iter().enumerate() {
            if i > 0 {
                self.line.push(',');
            }
            csv_field(name, &mut self.line);
        }
        self.write_line()
    }

    fn record(&mut self, sample: &Sample<'_>) -> Result<()> {
        use std::fmt::Write as _;
        row_of(sample, self.receiver_is_body, &mut self.row);
        self.line.clear();
        for (i, v) in self.row.iter().enumerate() {
            if i > 0 {
                self.line.push(',');
            }
            // Writing to a String cannot fail.
            let _ = write!(self.line, "{v}");
        }
        self.write_line()
    }

    fn finish(&mut self, outcome: &RunOutcome) -> Result<()> {
        let Some(mut out) = self.out.take() else {
            return Err(Error::Write {
                path: self.name.clone(),
                reason: "an earlier write failed".into(),
            });
        };
        out.flush().map_err(|e| write_error(&self.name, e))?;
        self.complete = matches!(outcome, RunOutcome::Completed { .. });
        Ok(())
    }
}

/// A CSV field, quoted when it holds a comma, a quote or a line break (RFC 4180).
pub fn csv_field(s: &str, out: &mut String) {
    if s.contains([',', '"', '\n', '\r']) {
        out.push('"');
        out.push_str(&s.replace('"', "\"\""));
        out.push('"');
    } else {
        out.push_str(s);
    }
}

#[cfg(feature = "parquet")]
/// Rows buffered before they are handed to the Parquet writer as one record batch.
const BATCH_ROWS: usize = 8192;

#[cfg(feature = "parquet")]
/// Rows per Parquet row group: bounds the writer's memory (65536 rows of 17 doubles are
/// 9 MB) whatever the run's length.
const ROW_GROUP_ROWS: usize = ROW_GROUP_ROWS_F64 as usize;

#[cfg(feature = "parquet")]
/// Writes the run as a Parquet file of `DOUBLE` columns named by [`column_names`].
pub struct ParquetRecorder {
    write_path: PathBuf,
    name: PathBuf,
    file: Option<File>,
    writer: Option<ArrowWriter<File>>,
    schema: Option<Arc<Schema>>,
    columns: Vec<Vec<f64>>,
    receiver_is_body: bool,
    row: Vec<f64>,
    info: Vec<KeyValue>,
    complete: bool,
}

#[cfg(feature = "parquet")]
impl std::fmt::Debug for ParquetRecorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ParquetRecorder")
            .field("write_path", &self.write_path)
            .field("complete", &self.complete)
            .finish()
    }
}

#[cfg(feature = "parquet")]
impl ParquetRecorder {
    /// A recorder writing to `write_path`, named `name` in messages.
    pub fn create_named(write_path: &Path, name: &Path) -> Result<Self> {
        let file = File::create(write_path).map_err(|e| write_error(name, e))?;
        Ok(ParquetRecorder {
            write_path: write_path.to_path_buf(),
            name: name.to_path_buf(),
            file: Some(file),
            writer: None,
            schema: None,
            columns: Vec::new(),
            receiver_is_body: false,
            row: Vec::new(),
            info: Vec::new(),
            complete: false,
        })
    }

    /// Whether the file is complete: finished with every write done (also when the run
    /// failed or was interrupted; the metadata then says so).
    pub fn is_complete(&self) -> bool {
        self.complete
    }

    /// The path written to.
    pub fn path(&self) -> &Path {
        &self.write_path
    }

    fn parquet_error(&self, e: impl std::fmt::Display) -> Error {
        Error::Write {
            path: self.name.clone(),
            reason: e.to_string(),
        }
    }

    /// Hands the buffered rows to the writer as one record batch.
    fn flush_batch(&mut self) -> Result<()> {
        if self.columns.first().is_none_or(|c| c.is_empty()) {
            return Ok(());
        }
        let (Some(schema), Some(_)) = (&self.schema, &self.writer) else {
            return Err(self.parquet_error("an earlier write failed"));
        };
        let arrays = self
            .columns
            .iter_mut()
            .map(|c| Arc::new(Float64Array::from(std::mem::take(c))) as _)
            .collect();
        let batch = RecordBatch::try_new(schema.clone(), arrays);
        let written = match batch {
            Ok(batch) => self.writer.as_mut().map(|w| w.write(&batch)),
            Err(e) => return Err(self.parquet_error(e)),
        };
        if let Some(Err(e)) = written {
            self.writer = None;
            return Err(self.parquet_error(e));
        }
        for c in &mut self.columns {
            c.reserve(BATCH_ROWS);
        }
        Ok(())
    }
}

#[cfg(feature = "parquet")]
impl Recorder for ParquetRecorder {
    fn start(&mut self, info: &RunInfo) -> Result<()> {
        self.receiver_is_body = info.receiver_is_body;
        let names = column_names(info);
        let schema = Arc::new(Schema::new(
            names
                .iter()
                .map(|n| Field::new(n, DataType::Float64, false))
                .collect::<Vec<_>>(),
        ));
        let props = WriterProperties::builder()
            .set_created_by(format!("mountsim {}", info.version))
            .set_dictionary_enabled(false)
            .set_statistics_enabled(EnabledStatistics::Chunk)
            .set_max_row_group_row_count(Some(ROW_GROUP_ROWS))
            .build();
        let Some(file) = self.file.take() else {
            return Err(self.parquet_error("started twice"));
        };
        let writer = ArrowWriter::try_new(file, schema.clone(), Some(props))
            .map_err(|e| self.parquet_error(e))?;
        self.writer = Some(writer);
        self.schema = Some(schema);
        self.columns = (0..names.len())
            .map(|_| Vec::with_capacity(BATCH_ROWS))
            .collect();
        self.info = vec![
            KeyValue::new("mountsim.scene_path".into(), info.scene_path.clone()),
            KeyValue::new("mountsim.scene".into(), info.scene_text.clone()),
            KeyValue::new(
                "mountsim.record_rate_hz".into(),
                info.record_rate_hz.to_string(),
            ),
        ];
        Ok(())
    }

    fn record(&mut self, sample: &Sample<'_>) -> Result<()> {
        if self.columns.is_empty() {
            return Err(self.parquet_error("a sample before the run started"));
        }
        row_of(sample, self.receiver_is_body, &mut self.row);
        for (c, v) in self.columns.iter_mut().zip(&self.row) {
            c.push(*v);
        }
        if self.columns[0].len() >= BATCH_ROWS {
            self.flush_batch()?;
        }
        Ok(())
    }

    fn finish(&mut self, outcome: &RunOutcome) -> Result<()> {
        self.flush_batch()?;
        let Some(mut writer) = self.writer.take() else {
            return Err(self.parquet_error("an earlier write failed"));
        };
        let (status, detail) = status_of(outcome);
        for kv in std::mem::take(&mut self.info) {
            writer.append_key_value_metadata(kv);
        }
        writer
            .append_key_value_metadata(KeyValue::new("mountsim.status".into(), status.to_string()));
        if !detail.is_empty() {
            writer
                .append_key_value_metadata(KeyValue::new("mountsim.status_detail".into(), detail));
        }
        if let RunOutcome::Completed { summary } = outcome {
            writer.append_key_value_metadata(KeyValue::new(
                "mountsim.summary".into(),
                summary.to_string(),
            ));
        }
        // Writes the footer; the output file syncs it to the disk when committed.
        writer.into_inner().map_err(|e| self.parquet_error(e))?;
        self.complete = true;
        Ok(())
    }
}

fn write_error(name: &Path, e: std::io::Error) -> Error {
    Error::Write {
        path: name.to_path_buf(),
        reason: e.to_string(),
    }
}
