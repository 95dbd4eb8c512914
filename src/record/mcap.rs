//! The MCAP recorder: a run as one `.mcap` file that Foxglove, the `mcap` CLI and the MCAP
//! readers of Python, C++ and TypeScript open directly.
//!
//! # Channels
//!
//! Every message carries its own `time_s` (simulated time, s) and is logged at
//! `log_time = publish_time = round(time_s * 1e9)` ns from the start of the simulation. Each
//! channel numbers its messages from 0 (`sequence`). All vectors are in the world frame, in SI
//! units.
//!
//! | topic                       | fields |
//! |-----------------------------|--------|
//! | `/engine/state`             | `time_s`, `position_m` \[3\], `orientation_xyzw` \[4\], `linear_velocity_m_s` \[3\], `angular_velocity_rad_s` \[3\], `linear_acceleration_m_s2` \[3\], `angular_acceleration_rad_s2` \[3\] |
//! | `/receiver/state`           | as `/engine/state`; only when the receiver is a body |
//! | `/mounts/<name>/transmitted`| `time_s`, `transmitted_acceleration_m_s2`, `bottom_force_n`, one channel per mount |
//! | `/rotors`                   | `time_s`, `crank_angle_rad`, `rpm`, `forces`: \[{`name`, `force_n` \[3\]}\] in the scene's order |
//! | `/mounts/<name>/nodes`      | `time_s`, `displacements_m` \[n\]; only with [`McapOptions::node_displacements`] |
//!
//! # Metadata records
//!
//! At the start: `scene` (`path`, `text`: the scene file as given), `mountsim` (`version`,
//! `record_rate_hz`, `duration_s`) and one `chain/<mount>` per mount (`element_counts`,
//! `node_masses_kg`, `stiffness_n_m`, `dashpots_n_s_m`, each a JSON array in a string, since
//! MCAP metadata values are strings). At the end: `run` (`status` = `completed`, `failed` or
//! `interrupted`, `time_s` when the run stopped early, `message` when it failed) and, for a
//! completed run, `summary` (`json`: the summary metrics as JSON).
//!
//! # Why JSON
//!
//! The schemas are JSON Schema (`jsonschema`) and the messages JSON (`json`): Foxglove
//! decodes and plots that pair natively, with the field descriptions (unit and frame) shown
//! from the schema, and any reader that has a JSON parser can use the file without generated
//! code. The cost is size and parse time, which zstd-compressed chunks mostly take back.
//! The numbers are written as the shortest decimal that parses back to the same `f64`, so a
//! correctly rounding parser (Python's, JavaScript's, Rust's `str::parse`) recovers them
//! exactly. A non-finite number would be written as `null`; the simulation stops before it
//! produces one.
//!
//! # Memory and failure
//!
//! The file is written in zstd-compressed chunks of about 1 MiB (uncompressed), so memory
//! stays bounded however long the run. [`Recorder::finish`] writes the summary section
//! (statistics, chunk and message indexes); a run that fails or is interrupted is finished
//! too, with its outcome, so the file is valid up to the last sample. Should the recorder be
//! dropped unfinished, the MCAP writer still writes the summary, silently.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions, Writer};
use serde::ser::{SerializeSeq, Serializer};
use serde::Serialize;
use serde_json::{json, Value};

use crate::error::{Error, Result};
use crate::record::{BodySample, MountSample, Recorder, RunInfo, RunOutcome, Sample};

/// The JSON Schema dialect the schemas declare.
const JSON_SCHEMA_DIALECT: &str = "https://json-schema.org/draft/2020-12/schema";

/// The uncompressed size at which a chunk is closed, bytes.
const CHUNK_SIZE_BYTES: u64 = 1 << 20;

/// Options of the MCAP recorder.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct McapOptions {
    /// Also record each mount's chain node displacements (`/mounts/<name>/nodes`). Default
    /// `false`: they multiply the file's size by the number of nodes.
    pub node_displacements: bool,
}

/// Where an MCAP recording goes: a file, or any seekable writer (tests use one that fails
/// after a given number of bytes).
pub trait McapSink: Write + Seek + Send {}

impl<T: Write + Seek + Send> McapSink for T {}

/// A [`Recorder`] that writes the run to an MCAP file (see the module documentation for the
/// channels and metadata).
pub struct McapRecorder {
    /// The file, for error messages.
    path: PathBuf,
    /// What to record.
    options: McapOptions,
    /// The writer; `None` once finished (or after a failed finish).
    writer: Option<Writer<BufWriter<Box<dyn McapSink>>>>,
    /// The first write error, if any: the file is then incomplete whatever follows.
    failed: Option<String>,
    /// Whether [`Recorder::finish`] wrote the summary section and flushed the file, with no
    /// write error before.
    complete: bool,
    /// The channels, known after `start`.
    channels: Option<Channels>,
    /// Scratch buffer for one serialised message.
    message_buf: Vec<u8>,
}

/// One channel and the sequence number of its next message.
#[derive(Debug)]
struct ChannelState {
    id: u16,
    sequence: u32,
}

/// The channels registered by `start`.
#[derive(Debug)]
struct Channels {
    engine: ChannelState,
    receiver: Option<ChannelState>,
    /// One per mount, in the scene's order.
    transmitted: Vec<ChannelState>,
    rotors: ChannelState,
    /// One per mount when node displacements are recorded, else empty.
    nodes: Vec<ChannelState>,
    rotor_names: Vec<String>,
}

impl McapRecorder {
    /// Creates (or truncates) the MCAP file at `path`. The caller has decided already that
    /// the file may be written (it does not exist, or `--force`).
    pub fn create(path: &Path, options: McapOptions) -> Result<Self> {
        let file = File::create(path).map_err(|e| write_error(path, e))?;
        Self::to_writer(Box::new(file), path, options)
    }

    /// A recorder writing to the file at `write_path` and naming `name` in its errors (the
    /// target of a temporary file being written).
    pub fn create_named(write_path: &Path, name: &Path, options: McapOptions) -> Result<Self> {
        let file = File::create(write_path).map_err(|e| write_error(name, e))?;
        Self::to_writer(Box::new(file), name, options)
    }

    /// A recorder writing to `sink`, naming `path` in its errors.
    pub fn to_writer(sink: Box<dyn McapSink>, path: &Path, options: McapOptions) -> Result<Self> {
        let file = sink;
        let writer = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            .chunk_size(Some(CHUNK_SIZE_BYTES))
            // One thread: the simulation already keeps the cores busy, and zstd's workers
            // would only contend with it.
            .compression_threads(0)
            .create(BufWriter::new(file))
            .map_err(|e| write_error(path, mcap_reason(&e)))?;
        Ok(Self {
            path: path.to_path_buf(),
            options,
            writer: Some(writer),
            failed: None,
            complete: false,
            channels: None,
            message_buf: Vec::with_capacity(1024),
        })
    }

    /// Whether the file is complete: finished, with every write done. A recording that is
    /// not complete must not be kept as if it were.
    pub fn is_complete(&self) -> bool {
        self.complete
    }

    /// Notes the first write failure of `result`.
    fn note<T>(&mut self, result: Result<T>) -> Result<T> {
        if let Err(e) = &result {
            self.failed.get_or_insert_with(|| e.to_string());
        }
        result
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// A write error naming this recorder's file.
    fn error(&self, reason: impl std::fmt::Display) -> Error {
        write_error(&self.path, reason)
    }

    /// The open writer, or an error once finished.
    fn writer(&mut self) -> Result<&mut Writer<BufWriter<Box<dyn McapSink>>>> {
        match self.writer.as_mut() {
            Some(w) => Ok(w),
            None => Err(write_error(&self.path, "the recording is already finished")),
        }
    }

    /// Registers a JSON Schema and a JSON channel on `topic`.
    fn add_channel(
        &mut self,
        schema_name: &str,
        schema: &Value,
        topic: &str,
        metadata: BTreeMap<String, String>,
    ) -> Result<ChannelState> {
        let data = serde_json::to_vec(schema).map_err(|e| self.error(e))?;
        let path = self.path.clone();
        let writer = self.writer()?;
        let schema_id = writer
            .add_schema(schema_name, "jsonschema", &data)
            .map_err(|e| write_error(&path, mcap_reason(&e)))?;
        let id = writer
            .add_channel(schema_id, topic, "json", &metadata)
            .map_err(|e| write_error(&path, mcap_reason(&e)))?;
        Ok(ChannelState { id, sequence: 0 })
    }

    /// Writes one metadata record.
    fn write_metadata(&mut self, name: &str, entries: Vec<(&str, String)>) -> Result<()> {
        let record = Metadata {
            name: name.to_owned(),
            metadata: entries
                .into_iter()
                .map(|(k, v)| (k.to_owned(), v))
                .collect(),
        };
        let path = self.path.clone();
        self.writer()?
            .write_metadata(&record)
            .map_err(|e| write_error(&path, mcap_reason(&e)))
    }

    /// Writes the start-of-run metadata records.
    fn write_start_metadata(&mut self, info: &RunInfo) -> Result<()> {
        self.write_metadata(
            "scene",
            vec![
                ("path", info.scene_path.clone()),
                ("text", info.scene_text.clone()),
            ],
        )?;
        self.write_metadata(
            "mountsim",
            vec![
                ("version", info.version.clone()),
                ("record_rate_hz", info.record_rate_hz.to_string()),
                ("duration_s", info.duration_s.to_string()),
            ],
        )?;
        for chain in &info.chains {
            let entries = vec![
                ("element_counts", self.to_json(&chain.element_counts)?),
                ("node_masses_kg", self.to_json(&chain.node_masses_kg)?),
                ("stiffness_n_m", self.to_json(&chain.stiffness_n_m)?),
                ("dashpots_n_s_m", self.to_json(&chain.dashpots_n_s_m)?),
            ];
            self.write_metadata(&format!("chain/{}", chain.mount), entries)?;
        }
        Ok(())
    }

    /// `value` as a JSON string.
    fn to_json<T: Serialize + ?Sized>(&self, value: &T) -> Result<String> {
        serde_json::to_string(value).map_err(|e| self.error(e))
    }

    /// Writes the end-of-run metadata records.
    fn write_outcome_metadata(&mut self, outcome: &RunOutcome) -> Result<()> {
        match outcome {
            RunOutcome::Completed { summary } => {
                self.write_metadata("run", vec![("status", "completed".to_owned())])?;
                let text = self.to_json(summary)?;
                self.write_metadata("summary", vec![("json", text)])
            }
            RunOutcome::Failed { time_s, message } => self.write_metadata(
                "run",
                vec![
                    ("status", "failed".to_owned()),
                    ("time_s", time_s.to_string()),
                    ("message", message.clone()),
                ],
            ),
            RunOutcome::Interrupted { time_s } => self.write_metadata(
                "run",
                vec![
                    ("status", "interrupted".to_owned()),
                    ("time_s", time_s.to_string()),
                ],
            ),
        }
    }

    /// The sample's lengths must match what `start` registered; a mismatch is a bug of the
    /// caller, reported rather than written as a malformed file.
    fn check_sample(&self, channels: &Channels, sample: &Sample<'_>) -> Result<()> {
        let counts = [
            (
                "mount samples",
                sample.mounts.len(),
                channels.transmitted.len(),
            ),
            (
                "rotor forces",
                sample.rotor_forces_n.len(),
                channels.rotor_names.len(),
            ),
        ];
        for (what, got, expected) in counts {
            if got != expected {
                return Err(self.error(format!(
                    "sample at t = {} s has {got} {what}, the recording was started with {expected}",
                    sample.time_s
                )));
            }
        }
        if channels.receiver.is_some() != sample.receiver.is_some() {
            return Err(self.error(format!(
                "sample at t = {} s {} a receiver state, the recording was started {} one",
                sample.time_s,
                if sample.receiver.is_some() {
                    "has"
                } else {
                    "lacks"
                },
                if channels.receiver.is_some() {
                    "with"
                } else {
                    "without"
                },
            )));
        }
        if !channels.nodes.is_empty() && sample.node_displacements_m.len() != channels.nodes.len() {
            return Err(self.error(format!(
                "sample at t = {} s has node displacements of {} mounts, expected {}",
                sample.time_s,
                sample.node_displacements_m.len(),
                channels.nodes.len()
            )));
        }
        Ok(())
    }

    /// Writes every channel's message for `sample`.
    fn write_sample(&mut self, channels: &mut Channels, sample: &Sample<'_>) -> Result<()> {
        let time_ns = time_ns(sample.time_s);
        let t = sample.time_s;
        self.write_message(
            &mut channels.engine,
            time_ns,
            &BodyMessage {
                time_s: t,
                body: &sample.engine,
            },
        )?;
        if let (Some(channel), Some(body)) = (channels.receiver.as_mut(), &sample.receiver) {
            self.write_message(channel, time_ns, &BodyMessage { time_s: t, body })?;
        }
        for (channel, mount) in channels.transmitted.iter_mut().zip(sample.mounts) {
            self.write_message(channel, time_ns, &MountMessage { time_s: t, mount })?;
        }
        let rotors = RotorsMessage {
            time_s: t,
            crank_angle_rad: sample.crank_angle_rad,
            rpm: sample.rpm,
            forces: RotorForces {
                names: &channels.rotor_names,
                forces_n: sample.rotor_forces_n,
            },
        };
        self.write_message(&mut channels.rotors, time_ns, &rotors)?;
        for (channel, displacements) in channels.nodes.iter_mut().zip(sample.node_displacements_m) {
            let message = NodesMessage {
                time_s: t,
                displacements_m: displacements,
            };
            self.write_message(channel, time_ns, &message)?;
        }
        Ok(())
    }

    /// Serialises `message` and writes it on `channel` at `time_ns`.
    fn write_message<T: Serialize>(
        &mut self,
        channel: &mut ChannelState,
        time_ns: u64,
        message: &T,
    ) -> Result<()> {
        self.message_buf.clear();
        serde_json::to_writer(&mut self.message_buf, message)
            .map_err(|e| write_error(&self.path, e))?;
        let header = MessageHeader {
            channel_id: channel.id,
            sequence: channel.sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        let Some(writer) = self.writer.as_mut() else {
            return Err(write_error(&self.path, "the recording is already finished"));
        };
        writer
            .write_to_known_channel(&header, &self.message_buf)
            .map_err(|e| write_error(&self.path, mcap_reason(&e)))?;
        channel.sequence = channel.sequence.wrapping_add(1);
        Ok(())
    }
}

impl Recorder for McapRecorder {
    fn start(&mut self, info: &RunInfo) -> Result<()> {
        let result = self.start_channels(info);
        self.note(result)
    }

    fn record(&mut self, sample: &Sample<'_>) -> Result<()> {
        self.writer()?;
        let Some(mut channels) = self.channels.take() else {
            return Err(self.error("a sample was recorded before the recording was started"));
        };
        // The channels are put back whatever happens, so that a failed write leaves the
        // recorder able to finish.
        let result = self
            .check_sample(&channels, sample)
            .and_then(|()| self.write_sample(&mut channels, sample));
        self.channels = Some(channels);
        self.note(result)
    }

    fn finish(&mut self, outcome: &RunOutcome) -> Result<()> {
        if self.writer.is_none() {
            // Finished already: nothing more to write.
            return Ok(());
        }
        let result = self.finish_file(outcome);
        self.complete = result.is_ok() && self.failed.is_none();
        self.note(result)
    }
}

impl McapRecorder {
    fn start_channels(&mut self, info: &RunInfo) -> Result<()> {
        if self.channels.is_some() {
            return Err(self.error("the recording is already started"));
        }
        self.writer()?;
        self.write_start_metadata(info)?;

        let body = body_schema();
        let engine = self.add_channel(
            "mountsim.BodyState",
            &body,
            "/engine/state",
            frame_metadata(&[("body", "engine")]),
        )?;
        let receiver = if info.receiver_is_body {
            Some(self.add_channel(
                "mountsim.BodyState",
                &body,
                "/receiver/state",
                frame_metadata(&[("body", "receiver")]),
            )?)
        } else {
            None
        };
        let transmitted_schema = transmitted_schema();
        let mut transmitted = Vec::with_capacity(info.mount_names.len());
        for name in &info.mount_names {
            transmitted.push(self.add_channel(
                "mountsim.MountTransmitted",
                &transmitted_schema,
                &format!("/mounts/{name}/transmitted"),
                frame_metadata(&[("mount", name.as_str())]),
            )?);
        }
        let rotors = self.add_channel(
            "mountsim.Rotors",
            &rotors_schema(),
            "/rotors",
            frame_metadata(&[]),
        )?;
        let mut nodes = Vec::new();
        if self.options.node_displacements {
            let nodes_schema = nodes_schema();
            for name in &info.mount_names {
                nodes.push(self.add_channel(
                    "mountsim.MountNodes",
                    &nodes_schema,
                    &format!("/mounts/{name}/nodes"),
                    frame_metadata(&[("mount", name.as_str())]),
                )?);
            }
        }
        self.channels = Some(Channels {
            engine,
            receiver,
            transmitted,
            rotors,
            nodes,
            rotor_names: info.rotor_names.clone(),
        });
        Ok(())
    }

    fn finish_file(&mut self, outcome: &RunOutcome) -> Result<()> {
        let metadata = self.write_outcome_metadata(outcome);
        // Taken out now so that any later call is a no-op, even if this one fails; a writer
        // dropped on an error below finishes itself as far as it can.
        let Some(mut writer) = self.writer.take() else {
            return metadata;
        };
        metadata?;
        writer.finish().map_err(|e| self.error(mcap_reason(&e)))?;
        let mut sink = writer
            .into_inner()
            .into_inner()
            .map_err(|e| self.error(e.into_error()))?;
        sink.flush().map_err(|e| self.error(e))
    }
}

impl std::fmt::Debug for McapRecorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapRecorder")
            .field("path", &self.path)
            .field("options", &self.options)
            .field("finished", &self.writer.is_none())
            .field("channels", &self.channels)
            .finish_non_exhaustive()
    }
}

/// The reason of an MCAP error: for an I/O failure, the OS's message (the `mcap` crate's
/// own text for it does not carry it).
fn mcap_reason(e: &mcap::McapError) -> String {
    match e {
        mcap::McapError::Io(io) => io.to_string(),
        other => other.to_string(),
    }
}

/// An MCAP or I/O failure on `path`.
fn write_error(path: &Path, reason: impl std::fmt::Display) -> Error {
    Error::Write {
        path: path.to_path_buf(),
        reason: reason.to_string(),
    }
}

/// Simulated time in MCAP nanoseconds, rounded to the nearest (negative times saturate at 0).
fn time_ns(time_s: f64) -> u64 {
    (time_s * 1e9).round() as u64
}

/// Channel metadata: the frame of every vector, plus `extra`.
fn frame_metadata(extra: &[(&str, &str)]) -> BTreeMap<String, String> {
    std::iter::once(("frame", "world"))
        .chain(extra.iter().copied())
        .map(|(k, v)| (k.to_owned(), v.to_owned()))
        .collect()
}

// --- messages ---

/// `/engine/state`, `/receiver/state`.
#[derive(Serialize)]
struct BodyMessage<'a> {
    time_s: f64,
    #[serde(flatten)]
    body: &'a BodySample,
}

/// `/mounts/<name>/transmitted`.
#[derive(Serialize)]
struct MountMessage<'a> {
    time_s: f64,
    #[serde(flatten)]
    mount: &'a MountSample,
}

/// `/rotors`.
#[derive(Serialize)]
struct RotorsMessage<'a> {
    time_s: f64,
    crank_angle_rad: f64,
    rpm: f64,
    forces: RotorForces<'a>,
}

/// The rotors' forces as `[{name, force_n}]`, serialised without building a `Vec`.
struct RotorForces<'a> {
    names: &'a [String],
    forces_n: &'a [[f64; 3]],
}

impl Serialize for RotorForces<'_> {
    fn serialize<S: Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct RotorForce<'a> {
            name: &'a str,
            force_n: &'a [f64; 3],
        }
        let mut seq = serializer.serialize_seq(Some(self.forces_n.len()))?;
        for (name, force_n) in self.names.iter().zip(self.forces_n) {
            seq.serialize_element(&RotorForce { name, force_n })?;
        }
        seq.end()
    }
}

/// `/mounts/<name>/nodes`.
#[derive(Serialize)]
struct NodesMessage<'a> {
    time_s: f64,
    displacements_m: &'a [f64],
}

// --- schemas ---

/// A number property.
fn number(description: &str) -> Value {
    json!({ "type": "number", "description": description })
}

/// A fixed-length number array property.
fn vector(len: usize, description: &str) -> Value {
    json!({
        "type": "array",
        "items": { "type": "number" },
        "minItems": len,
        "maxItems": len,
        "description": description,
    })
}

/// An object schema whose properties are all required.
fn object_schema(title: &str, description: &str, properties: &[(&str, Value)]) -> Value {
    let required: Vec<&str> = properties.iter().map(|(name, _)| *name).collect();
    let properties: serde_json::Map<String, Value> = properties
        .iter()
        .map(|(name, schema)| ((*name).to_owned(), schema.clone()))
        .collect();
    json!({
        "$schema": JSON_SCHEMA_DIALECT,
        "title": title,
        "description": description,
        "type": "object",
        "properties": properties,
        "required": required,
    })
}

/// The simulated-time property every message has.
fn time_property() -> (&'static str, Value) {
    (
        "time_s",
        number("simulated time since the start of the run, s"),
    )
}

/// `mountsim.BodyState`.
fn body_schema() -> Value {
    object_schema(
        "mountsim.BodyState",
        "the state of a rigid body (engine block or receiver); vectors in the world frame",
        &[
            time_property(),
            (
                "position_m",
                vector(
                    3,
                    "position of the body frame's origin [x, y, z], world frame, m",
                ),
            ),
            (
                "orientation_xyzw",
                vector(
                    4,
                    "orientation quaternion [x, y, z, w], body frame to world frame, unitless",
                ),
            ),
            (
                "linear_velocity_m_s",
                vector(
                    3,
                    "velocity of the centre of mass [x, y, z], world frame, m/s",
                ),
            ),
            (
                "angular_velocity_rad_s",
                vector(3, "angular velocity [x, y, z], world frame, rad/s"),
            ),
            (
                "linear_acceleration_m_s2",
                vector(
                    3,
                    "acceleration of the centre of mass [x, y, z], world frame, m/s^2",
                ),
            ),
            (
                "angular_acceleration_rad_s2",
                vector(3, "angular acceleration [x, y, z], world frame, rad/s^2"),
            ),
        ],
    )
}

/// `mountsim.MountTransmitted`.
fn transmitted_schema() -> Value {
    object_schema(
        "mountsim.MountTransmitted",
        "what one mount passes to the receiver",
        &[
            time_property(),
            (
                "transmitted_acceleration_m_s2",
                number(
                    "receiver acceleration at the mount's bottom point along the mount axis \
                     (the transmitted acceleration), m/s^2",
                ),
            ),
            (
                "bottom_force_n",
                number(
                    "force in the mount's bottom spring along the mount axis, compression \
                     positive, static preload included, N",
                ),
            ),
        ],
    )
}

/// `mountsim.Rotors`.
fn rotors_schema() -> Value {
    let force = json!({
        "type": "object",
        "properties": {
            "name": { "type": "string", "description": "the rotor's name in the scene" },
            "force_n": vector(3, "the rotor's force on the engine block [x, y, z], world frame, N"),
        },
        "required": ["name", "force_n"],
    });
    object_schema(
        "mountsim.Rotors",
        "the crank and the forces of the rotating and reciprocating parts",
        &[
            time_property(),
            ("crank_angle_rad", number("crank angle theta, rad")),
            ("rpm", number("crank speed, rev/min")),
            (
                "forces",
                json!({
                    "type": "array",
                    "items": force,
                    "description": "each rotor's force on the engine block, in the scene's order",
                }),
            ),
        ],
    )
}

/// `mountsim.MountNodes`.
fn nodes_schema() -> Value {
    object_schema(
        "mountsim.MountNodes",
        "the displacements of one mount's lumped chain nodes",
        &[
            time_property(),
            (
                "displacements_m",
                json!({
                    "type": "array",
                    "items": { "type": "number" },
                    "description": "each chain node's displacement along the mount axis from \
                                    the unloaded state, engine side first, m",
                }),
            ),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_rounds_to_the_nearest_nanosecond() {
        assert_eq!(time_ns(0.0), 0);
        assert_eq!(time_ns(1e-4), 100_000);
        assert_eq!(time_ns(0.1 + 0.2), 300_000_000);
        assert_eq!(time_ns(-1.0), 0);
    }

    #[test]
    fn schemas_require_every_property() {
        for schema in [
            body_schema(),
            transmitted_schema(),
            rotors_schema(),
            nodes_schema(),
        ] {
            let properties = schema["properties"].as_object().expect("properties");
            let required = schema["required"].as_array().expect("required");
            assert_eq!(properties.len(), required.len());
            for (name, property) in properties {
                assert!(required.iter().any(|r| r == name), "{name}");
                assert!(property["type"].is_string(), "{name}");
                assert!(property["description"].is_string(), "{name}");
            }
        }
    }
}
