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
//! | `/mounts/<name>/transmitted`| `time_s`, `transmitted_acceleration_m_s2`, `bottom_force_n`, and `snubber_force_n` for a mount with a snubber; one channel per mount |
//! | `/rotors`                   | `time_s`, `crank_angle_rad`, `rpm`, `forces`: \[{`name`, `force_n` \[3\]}\] in the scene's order |
//! | `/mounts/<name>/nodes`      | `time_s`, `displacements_m` \[n\]; only with [`McapOptions::node_displacements`] |
//! | `/snubbers/contacts`        | `time_s`, `mount`, `side` (`compression`, `rebound`), `phase` (`engage`, `release`), `penetration_rate_m_s`, `peak_force_n` and `duration_s` (numbers at release, `null` at engagement); one message per contact event, registered at the first |
//! | `/tf`                       | `foxglove.FrameTransforms`; only with [`McapRecorder::with_geometry`] |
//! | `/scene`                    | `foxglove.SceneUpdate`; only with [`McapRecorder::with_geometry`] |
//!
//! # Metadata records
//!
//! At the start: `scene` (`path`, `text`: the scene file as given), `mountsim` (`version`,
//! `record_rate_hz`, `duration_s`) and one `chain/<mount>` per mount (`element_counts`,
//! `node_masses_kg`, `stiffness_n_m`, `dashpots_n_s_m`, each a JSON array in a string, since
//! MCAP metadata values are strings). At the end: `run` (`status` = `completed`, `failed` or
//! `interrupted`, `time_s` when the run stopped early, `message` when it failed) and, for a
//! completed run, `summary` (`json`: the summary metrics as JSON). With geometry, also
//! `geometry` at the start (`json`: the [`SceneGeometry`], display gain and force scale
//! included).
//!
//! # Foxglove 3D
//!
//! Foxglove's 3D panel draws only its own well-known schemas, so with
//! [`McapRecorder::with_geometry`] the recorder also writes two channels in their official
//! names and field layouts (the JSON Schemas embedded here are written for this crate; the
//! test suite validates the messages against the `@foxglove/schemas` package's own). Both
//! are written at every [`SCENE_DECIMATION`]-th sample only, from the first: they are for
//! looking at. Their `timestamp`s equal the log time.
//!
//! - `/tf` (`foxglove.FrameTransforms`): the frames `engine` and, for a receiver body,
//!   `receiver`, children of `world`. The translation is `o + g (p - p0)`: the body's
//!   reference origin `o` ([`BodyGeometry::origin_m`]), plus its displacement since the
//!   first recorded sample (`p0`) times the display gain `g` ([`SceneGeometry::display_gain`]);
//!   the rotation is the body's orientation, not amplified.
//! - `/scene` (`foxglove.SceneUpdate`): one entity per body in its own frame (a cube about
//!   the centre of mass of size twice the half sizes, the centre of mass and the attachment
//!   points as spheres, text labels stating the gain and the force scale), `ground` for a
//!   fixed receiver's attachment points, one `mount/<name>` line strip per mount in `world`
//!   from the engine attachment point to the receiver attachment point, both moved with
//!   their displayed bodies (through the chain nodes when the samples carry their
//!   displacements: each node on the line between the ends plus `g` times its own
//!   deformation along the axis, coloured by its segment's material), and `rotor_forces`:
//!   one arrow per rotor at its point in the engine frame, along the force, `|F| / s` long
//!   with `s` = [`SceneGeometry::force_n_per_m`]. Every entity is sent again in every
//!   update (lifetime 0, replaced by id), so the panel shows the whole scene from any
//!   instant it seeks to.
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

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::error::{Error, Result};
use crate::record::geometry::{BodyGeometry, SceneGeometry};
use crate::record::{BodySample, ContactEvent, MountSample, Recorder, RunInfo, RunOutcome, Sample};

/// The JSON Schema dialect the schemas declare.
const JSON_SCHEMA_DIALECT: &str = "https://json-schema.org/draft/2020-12/schema";

/// The uncompressed size at which a chunk is closed, bytes.
const CHUNK_SIZE_BYTES: u64 = 1 << 20;

/// The Foxglove 3D channels (`/tf`, `/scene`) are written at every this many samples (from
/// the first), as the Rerun recorder's 3D view: at the standard 10 kHz recording rate that is
/// 1 kHz, ample for motions of a few hundred hertz, for about 9 % more file (standard
/// scene, 1 s, without node displacements; about 24 % more with them).
pub const SCENE_DECIMATION: u64 = 10;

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
    /// What the Foxglove 3D channels draw; `None`: they are not written.
    geometry: Option<SceneGeometry>,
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
    /// The mounts' names, for the contact events.
    mount_names: Vec<String>,
    /// `/snubbers/contacts`, registered at the first contact event.
    contacts: Option<ChannelState>,
    /// The Foxglove 3D channels, with geometry only.
    scene: Option<Scene3d>,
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
            geometry: None,
        })
    }

    /// Also writes the Foxglove 3D channels `/tf` and `/scene` of `geometry` (module
    /// documentation, *Foxglove 3D*), and a `geometry` metadata record. To be called before
    /// [`Recorder::start`], which checks that `geometry` has the run's mounts, rotors and
    /// receiver.
    pub fn with_geometry(mut self, geometry: SceneGeometry) -> Self {
        self.geometry = Some(geometry);
        self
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
        if let Some(scene) = channels.scene.as_mut() {
            self.write_scene(scene, time_ns, sample)?;
        }
        Ok(())
    }

    /// Writes one contact event on `/snubbers/contacts`, registering the channel first if
    /// this is the first event.
    fn write_contact(&mut self, channels: &mut Channels, event: &ContactEvent) -> Result<()> {
        let Some(mount) = channels.mount_names.get(event.mount) else {
            return Err(self.error(format!(
                "contact event of mount {}, but the run has {} mounts",
                event.mount,
                channels.mount_names.len()
            )));
        };
        let mut channel = match channels.contacts.take() {
            Some(c) => c,
            None => self.add_channel(
                "mountsim.SnubberContact",
                &contact_schema(),
                "/snubbers/contacts",
                frame_metadata(&[]),
            )?,
        };
        let message = ContactMessage {
            time_s: event.time_s,
            mount,
            side: event.side.name(),
            phase: event.phase.name(),
            penetration_rate_m_s: event.penetration_rate_m_s,
            peak_force_n: event.peak_force_n,
            duration_s: event.duration_s,
        };
        let result = self.write_message(&mut channel, time_ns(event.time_s), &message);
        channels.contacts = Some(channel);
        result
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

    fn contact(&mut self, event: &ContactEvent) -> Result<()> {
        self.writer()?;
        let Some(mut channels) = self.channels.take() else {
            return Err(self.error("a contact was recorded before the recording was started"));
        };
        let result = self.write_contact(&mut channels, event);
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
        let scene = match self.geometry.take() {
            Some(geometry) => Some(self.start_scene(info, geometry)?),
            None => None,
        };
        self.channels = Some(Channels {
            engine,
            receiver,
            transmitted,
            rotors,
            nodes,
            rotor_names: info.rotor_names.clone(),
            mount_names: info.mount_names.clone(),
            contacts: None,
            scene,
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

/// `/snubbers/contacts`.
#[derive(Serialize)]
struct ContactMessage<'a> {
    time_s: f64,
    mount: &'a str,
    side: &'static str,
    phase: &'static str,
    penetration_rate_m_s: f64,
    peak_force_n: Option<f64>,
    duration_s: Option<f64>,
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
    let mut schema = object_schema(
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
    );
    // Present only on the channels of mounts with a snubber, so not in `required`.
    schema["properties"]["snubber_force_n"] = number(
        "the snubber's contact force along the compression (positive the compression stop, \
         negative the rebound stop, zero while open), N; only for a mount with a snubber",
    );
    schema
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

/// `mountsim.SnubberContact`.
fn contact_schema() -> Value {
    let nullable =
        |description: &str| json!({ "type": ["number", "null"], "description": description });
    let word = |values: &[&str], description: &str| json!({ "type": "string", "enum": values, "description": description });
    object_schema(
        "mountsim.SnubberContact",
        "a snubber stop of a mount closing (engage) or opening (release)",
        &[
            (
                "time_s",
                number("simulated time of the event, interpolated between two steps, s"),
            ),
            (
                "mount",
                json!({ "type": "string", "description": "the mount's name in the scene" }),
            ),
            (
                "side",
                word(
                    &["compression", "rebound"],
                    "which stop: compression or rebound",
                ),
            ),
            (
                "phase",
                word(&["engage", "release"], "the stop closes or opens"),
            ),
            (
                "penetration_rate_m_s",
                number(
                    "rate of penetration at the event: the closing speed (positive) at \
                     engagement, the opening speed (negative) at release, m/s",
                ),
            ),
            (
                "peak_force_n",
                nullable("the contact's largest force, N; null at engagement"),
            ),
            (
                "duration_s",
                nullable("how long the stop was closed, s; null at engagement"),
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

// --- Foxglove 3D ---

/// The frame every other frame is a child of.
const WORLD_FRAME: &str = "world";

/// Colours, RGBA in 0..1.
const ENGINE_COLOR: Rgba = Rgba::new(0.78, 0.31, 0.24, 0.55);
const RECEIVER_COLOR: Rgba = Rgba::new(0.43, 0.43, 0.51, 0.55);
const CENTER_OF_MASS_COLOR: Rgba = Rgba::new(1.0, 1.0, 1.0, 1.0);
const ATTACHMENT_COLOR: Rgba = Rgba::new(1.0, 0.78, 0.0, 1.0);
const MOUNT_COLOR: Rgba = Rgba::new(0.85, 0.85, 0.85, 1.0);
const ARROW_COLOR: Rgba = Rgba::new(0.0, 0.63, 1.0, 1.0);
const TEXT_COLOR: Rgba = Rgba::new(1.0, 1.0, 1.0, 1.0);
/// The chain nodes' colours, one per material in order of first appearance (cycled).
const MATERIAL_COLORS: [Rgba; 6] = [
    Rgba::new(0.20, 0.63, 0.17, 1.0),
    Rgba::new(0.65, 0.81, 0.89, 1.0),
    Rgba::new(0.89, 0.10, 0.11, 1.0),
    Rgba::new(0.99, 0.75, 0.44, 1.0),
    Rgba::new(0.42, 0.24, 0.60, 1.0),
    Rgba::new(0.69, 0.35, 0.16, 1.0),
];

/// The state of the Foxglove 3D channels.
#[derive(Debug)]
struct Scene3d {
    geometry: SceneGeometry,
    tf: ChannelState,
    scene: ChannelState,
    /// Samples seen so far (the decimation counts them).
    samples: u64,
    /// The engine's and the receiver's positions at the first sample, m.
    engine_p0_m: Option<[f64; 3]>,
    receiver_p0_m: Option<[f64; 3]>,
    /// Each mount's node displacements at the first sample that carried them, m.
    nodes_u0_m: Option<Vec<Vec<f64>>>,
    /// Each mount's node colours, by material.
    node_colors: Vec<Vec<Rgba>>,
    /// The messages, built once and updated in place.
    transforms: FrameTransformsMessage,
    update: SceneUpdateMessage,
    /// Index in `update.entities` of the first mount's entity and of the rotor forces'.
    first_mount_entity: usize,
    rotor_entity: usize,
}

impl McapRecorder {
    /// Checks `geometry` against the run, registers `/tf` and `/scene` and writes the
    /// `geometry` metadata record.
    fn start_scene(&mut self, info: &RunInfo, geometry: SceneGeometry) -> Result<Scene3d> {
        let mount_names: Vec<&str> = geometry.mounts.iter().map(|m| m.name.as_str()).collect();
        let rotor_names: Vec<&str> = geometry.rotors.iter().map(|r| r.name.as_str()).collect();
        if mount_names != info.mount_names
            || rotor_names != info.rotor_names
            || geometry.receiver.is_some() != info.receiver_is_body
        {
            return Err(self.error(format!(
                "the scene geometry (mounts {mount_names:?}, rotors {rotor_names:?}, {} receiver) \
                 is not the run's (mounts {:?}, rotors {:?}, {} receiver)",
                if geometry.receiver.is_some() {
                    "a"
                } else {
                    "a fixed"
                },
                info.mount_names,
                info.rotor_names,
                if info.receiver_is_body {
                    "a"
                } else {
                    "a fixed"
                },
            )));
        }
        let text = self.to_json(&geometry)?;
        self.write_metadata("geometry", vec![("json", text)])?;
        let scales = [
            ("display_gain", geometry.display_gain.to_string()),
            ("force_n_per_m", geometry.force_n_per_m.to_string()),
        ];
        let mut metadata = frame_metadata(&[]);
        metadata.extend(scales.iter().map(|(k, v)| ((*k).to_owned(), v.clone())));
        let tf = self.add_channel(
            "foxglove.FrameTransforms",
            &frame_transforms_schema(),
            "/tf",
            metadata.clone(),
        )?;
        let scene = self.add_channel(
            "foxglove.SceneUpdate",
            &scene_update_schema(),
            "/scene",
            metadata,
        )?;
        Ok(Scene3d::new(geometry, tf, scene))
    }

    /// Writes `/tf` and `/scene` for `sample`, at every [`SCENE_DECIMATION`]-th sample.
    fn write_scene(
        &mut self,
        scene: &mut Scene3d,
        time_ns: u64,
        sample: &Sample<'_>,
    ) -> Result<()> {
        let index = scene.samples;
        scene.samples += 1;
        let carries_nodes = !sample.node_displacements_m.is_empty();
        if carries_nodes {
            let expected: Vec<usize> = scene
                .geometry
                .mounts
                .iter()
                .map(|m| m.node_fractions.len())
                .collect();
            let got: Vec<usize> = sample.node_displacements_m.iter().map(Vec::len).collect();
            if got != expected {
                return Err(self.error(format!(
                    "sample at t = {} s has node displacements of {got:?} nodes per mount, \
                     the scene geometry has {expected:?}",
                    sample.time_s
                )));
            }
        }
        let engine_p0_m = *scene.engine_p0_m.get_or_insert(sample.engine.position_m);
        let receiver_p0_m = sample
            .receiver
            .map(|r| *scene.receiver_p0_m.get_or_insert(r.position_m));
        if carries_nodes && scene.nodes_u0_m.is_none() {
            scene.nodes_u0_m = Some(sample.node_displacements_m.to_vec());
        }
        if !index.is_multiple_of(SCENE_DECIMATION) {
            return Ok(());
        }
        let timestamp = Time::of_ns(time_ns);
        let gain = scene.geometry.display_gain;

        let engine = DisplayedPose::of(
            &sample.engine,
            scene.geometry.engine.origin_m,
            engine_p0_m,
            gain,
        );
        let receiver = match (&scene.geometry.receiver, &sample.receiver, receiver_p0_m) {
            (Some(geometry), Some(body), Some(p0)) => {
                Some(DisplayedPose::of(body, geometry.origin_m, p0, gain))
            }
            _ => None,
        };
        for (transform, pose) in scene
            .transforms
            .transforms
            .iter_mut()
            .zip(std::iter::once(&engine).chain(receiver.as_ref()))
        {
            transform.timestamp = timestamp;
            transform.translation = Vec3::from(pose.translation_m);
            transform.rotation = Quat::from(pose.quaternion_xyzw);
        }

        for entity in &mut scene.update.entities {
            entity.timestamp = timestamp;
        }
        let nodes = match (&scene.nodes_u0_m, carries_nodes) {
            (Some(u0), true) => Some((sample.node_displacements_m, u0.as_slice())),
            _ => None,
        };
        for (k, mount) in scene.geometry.mounts.iter().enumerate() {
            let top = engine.apply(mount.engine_point_m);
            let bottom = match &receiver {
                Some(pose) => pose.apply(mount.receiver_point_m),
                None => mount.receiver_point_m,
            };
            let line = &mut scene.update.entities[scene.first_mount_entity + k].lines[0];
            line.points.clear();
            line.colors.clear();
            line.points.push(Vec3::from(top));
            if let Some((u, u0)) = nodes.filter(|(u, _)| !u[k].is_empty()) {
                let (u, u0) = (&u[k], &u0[k]);
                let last = u.len().saturating_sub(1);
                let end_top = u[0] - u0[0];
                let end_bottom = u[last] - u0[last];
                line.colors.push(MOUNT_COLOR);
                for (n, &s) in mount.node_fractions.iter().enumerate() {
                    // The node's own deformation: its displacement less the line between
                    // the ends' (which the bodies' displayed poses already show).
                    let own = (u[n] - u0[n]) - ((1.0 - s) * end_top + s * end_bottom);
                    line.points.push(Vec3::from(std::array::from_fn(|i| {
                        top[i] + s * (bottom[i] - top[i]) + gain * own * mount.direction[i]
                    })));
                    let color = scene.node_colors[k].get(n).copied();
                    line.colors.push(color.unwrap_or(MOUNT_COLOR));
                }
                line.colors.push(MOUNT_COLOR);
            }
            line.points.push(Vec3::from(bottom));
        }

        let engine_size_m = scene.geometry.engine_size_m();
        let arrows = &mut scene.update.entities[scene.rotor_entity].arrows;
        for ((arrow, rotor), force_n) in arrows
            .iter_mut()
            .zip(&scene.geometry.rotors)
            .zip(sample.rotor_forces_n)
        {
            *arrow = Arrow::of_force(
                rotor.point_m,
                engine
                    .rotation
                    .inverse_transform_vector(&Vector3::from(*force_n)),
                scene.geometry.force_n_per_m,
                engine_size_m,
            );
        }

        let (tf, update) = (&scene.transforms, &scene.update);
        self.write_message(&mut scene.tf, time_ns, tf)?;
        self.write_message(&mut scene.scene, time_ns, update)
    }
}

impl Scene3d {
    /// The scene's static parts, and room for its moving ones.
    fn new(geometry: SceneGeometry, tf: ChannelState, scene: ChannelState) -> Self {
        let zero = Time::default();
        let size_m = geometry.engine_size_m();
        let transform = |child: &str| FrameTransform {
            timestamp: zero,
            parent_frame_id: WORLD_FRAME.to_owned(),
            child_frame_id: child.to_owned(),
            translation: Vec3::default(),
            rotation: Quat::IDENTITY,
        };
        let mut transforms = vec![transform(&geometry.engine.name)];
        if let Some(receiver) = &geometry.receiver {
            transforms.push(transform(&receiver.name));
        }

        let scales = format!(
            "motion x{}, force arrows {} N/m",
            geometry.display_gain, geometry.force_n_per_m
        );
        let mut entities = vec![body_entity(
            &geometry.engine,
            ENGINE_COLOR,
            size_m,
            &scales,
            true,
        )];
        if let Some(receiver) = &geometry.receiver {
            entities.push(body_entity(
                receiver,
                RECEIVER_COLOR,
                size_m,
                &scales,
                false,
            ));
        } else {
            let mut ground = SceneEntity::new(WORLD_FRAME, "ground");
            ground.spheres = geometry
                .mounts
                .iter()
                .map(|m| Sphere::at(m.receiver_point_m, 0.04 * size_m, ATTACHMENT_COLOR))
                .collect();
            entities.push(ground);
        }

        let mut materials: Vec<&str> = Vec::new();
        let mut node_colors = Vec::with_capacity(geometry.mounts.len());
        let first_mount_entity = entities.len();
        for mount in &geometry.mounts {
            let colors = mount
                .node_materials
                .iter()
                .map(|name| {
                    let index = match materials.iter().position(|m| m == name) {
                        Some(i) => i,
                        None => {
                            materials.push(name);
                            materials.len() - 1
                        }
                    };
                    MATERIAL_COLORS[index % MATERIAL_COLORS.len()]
                })
                .collect();
            node_colors.push(colors);
            let mut entity = SceneEntity::new(WORLD_FRAME, &format!("mount/{}", mount.name));
            entity.frame_locked = false;
            entity.metadata = vec![
                KeyValue::new("mount", &mount.name),
                KeyValue::new("length_m", &mount.length_m.to_string()),
            ];
            entity.lines = vec![Line {
                line_type: LINE_STRIP,
                pose: Pose::IDENTITY,
                thickness: 0.01 * size_m,
                scale_invariant: false,
                points: Vec::with_capacity(mount.node_fractions.len() + 2),
                color: MOUNT_COLOR,
                colors: Vec::with_capacity(mount.node_fractions.len() + 2),
                indices: Empty,
            }];
            entities.push(entity);
        }
        // Which colour is which material, on every mount's entity.
        let legend: Vec<KeyValue> = materials
            .iter()
            .enumerate()
            .map(|(i, name)| {
                let c = MATERIAL_COLORS[i % MATERIAL_COLORS.len()];
                KeyValue::new(
                    &format!("material {name}"),
                    &format!("rgb({}, {}, {})", c.r, c.g, c.b),
                )
            })
            .collect();
        for entity in &mut entities[first_mount_entity..] {
            entity.metadata.extend(legend.iter().cloned());
        }

        let rotor_entity = entities.len();
        let mut rotors = SceneEntity::new(&geometry.engine.name, "rotor_forces");
        rotors.metadata = std::iter::once(KeyValue::new(
            "force_n_per_m",
            &geometry.force_n_per_m.to_string(),
        ))
        .chain(
            geometry
                .rotors
                .iter()
                .enumerate()
                .map(|(i, r)| KeyValue::new(&format!("arrow {i}"), &r.name)),
        )
        .collect();
        rotors.arrows = geometry
            .rotors
            .iter()
            .map(|r| Arrow::of_force(r.point_m, Vector3::zeros(), 1.0, size_m))
            .collect();
        entities.push(rotors);

        Scene3d {
            geometry,
            tf,
            scene,
            samples: 0,
            engine_p0_m: None,
            receiver_p0_m: None,
            nodes_u0_m: None,
            node_colors,
            transforms: FrameTransformsMessage { transforms },
            update: SceneUpdateMessage {
                deletions: Empty,
                entities,
            },
            first_mount_entity,
            rotor_entity,
        }
    }
}

/// A body's entity, in its own frame: its box about the centre of mass, the centre of mass
/// and the attachment points as spheres, and labels (`scales` on the body's; the points'
/// names with `name_points`, once per mount is enough).
fn body_entity(
    body: &BodyGeometry,
    color: Rgba,
    engine_size_m: f64,
    scales: &str,
    name_points: bool,
) -> SceneEntity {
    let mut entity = SceneEntity::new(&body.name, &body.name);
    let [hx, hy, hz] = body.half_sizes_m;
    let com = body.center_of_mass_m;
    entity.metadata = vec![KeyValue::new("body", &body.name)];
    entity.cubes = vec![Cube {
        pose: Pose::at(com),
        size: Vec3::from(body.half_sizes_m.map(|h| 2.0 * h)),
        color,
    }];
    entity.spheres = std::iter::once(Sphere::at(com, 0.05 * engine_size_m, CENTER_OF_MASS_COLOR))
        .chain(
            body.points_m
                .iter()
                .map(|(_, p)| Sphere::at(*p, 0.04 * engine_size_m, ATTACHMENT_COLOR)),
        )
        .collect();
    let label_offset_m = 0.08 * engine_size_m;
    entity.texts = std::iter::once(Text::at(
        [com[0], com[1], com[2] + hz.max(hx.min(hy)) + label_offset_m],
        format!("{} ({scales})", body.name),
    ))
    .chain(
        body.points_m
            .iter()
            .filter(|_| name_points)
            .map(|(name, p)| {
                // Beside the point, away from the box's centre.
                let side = if p[2] >= com[2] { 1.0 } else { -1.0 };
                Text::at([p[0], p[1], p[2] + side * label_offset_m], name.clone())
            }),
    )
    .collect();
    entity
}

/// A body's pose as displayed: `o + g (p - p0)` and its orientation.
struct DisplayedPose {
    translation_m: [f64; 3],
    /// The orientation as recorded, for `/tf` (the identity for a zero quaternion).
    quaternion_xyzw: [f64; 4],
    /// The same, normalised, to move points.
    rotation: UnitQuaternion<f64>,
}

impl DisplayedPose {
    fn of(body: &BodySample, origin_m: [f64; 3], p0_m: [f64; 3], gain: f64) -> Self {
        let [x, y, z, w] = body.orientation_xyzw;
        let q = Quaternion::new(w, x, y, z);
        let norm = q.norm();
        let (quaternion_xyzw, rotation) = if norm.is_finite() && norm > 1e-12 {
            (body.orientation_xyzw, UnitQuaternion::from_quaternion(q))
        } else {
            ([0.0, 0.0, 0.0, 1.0], UnitQuaternion::identity())
        };
        DisplayedPose {
            translation_m: std::array::from_fn(|i| {
                origin_m[i] + gain * (body.position_m[i] - p0_m[i])
            }),
            quaternion_xyzw,
            rotation,
        }
    }

    /// The world point of `local_m`, a point in the body's frame.
    fn apply(&self, local_m: [f64; 3]) -> [f64; 3] {
        let r = self.rotation.transform_vector(&Vector3::from(local_m));
        std::array::from_fn(|i| self.translation_m[i] + r[i])
    }
}

// --- Foxglove messages (field names and layout of the `foxglove.*` schemas) ---

/// `foxglove.FrameTransforms`.
#[derive(Debug, Serialize)]
struct FrameTransformsMessage {
    transforms: Vec<FrameTransform>,
}

/// `foxglove.FrameTransform`.
#[derive(Debug, Serialize)]
struct FrameTransform {
    timestamp: Time,
    parent_frame_id: String,
    child_frame_id: String,
    translation: Vec3,
    rotation: Quat,
}

/// `foxglove.SceneUpdate`.
#[derive(Debug, Serialize)]
struct SceneUpdateMessage {
    deletions: Empty,
    entities: Vec<SceneEntity>,
}

/// `foxglove.SceneEntity`.
#[derive(Debug, Serialize)]
struct SceneEntity {
    timestamp: Time,
    frame_id: String,
    id: String,
    lifetime: Time,
    frame_locked: bool,
    metadata: Vec<KeyValue>,
    arrows: Vec<Arrow>,
    cubes: Vec<Cube>,
    spheres: Vec<Sphere>,
    cylinders: Empty,
    lines: Vec<Line>,
    triangles: Empty,
    texts: Vec<Text>,
    models: Empty,
}

impl SceneEntity {
    /// An empty entity in `frame_id`, following it, that stays until replaced.
    fn new(frame_id: &str, id: &str) -> Self {
        SceneEntity {
            timestamp: Time::default(),
            frame_id: frame_id.to_owned(),
            id: id.to_owned(),
            lifetime: Time::default(),
            frame_locked: true,
            metadata: Vec::new(),
            arrows: Vec::new(),
            cubes: Vec::new(),
            spheres: Vec::new(),
            cylinders: Empty,
            lines: Vec::new(),
            triangles: Empty,
            texts: Vec::new(),
            models: Empty,
        }
    }
}

/// An array that is always empty (primitives mountsim does not draw).
#[derive(Debug, Clone, Copy)]
struct Empty;

impl Serialize for Empty {
    fn serialize<S: Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        serializer.serialize_seq(Some(0))?.end()
    }
}

/// `time` and `duration`: whole seconds and nanoseconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
struct Time {
    sec: u32,
    nsec: u32,
}

impl Time {
    fn of_ns(time_ns: u64) -> Self {
        Time {
            sec: u32::try_from(time_ns / 1_000_000_000).unwrap_or(u32::MAX),
            nsec: (time_ns % 1_000_000_000) as u32,
        }
    }
}

/// `foxglove.Vector3` and `foxglove.Point3`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
struct Vec3 {
    x: f64,
    y: f64,
    z: f64,
}

impl From<[f64; 3]> for Vec3 {
    fn from([x, y, z]: [f64; 3]) -> Self {
        Vec3 { x, y, z }
    }
}

/// `foxglove.Quaternion`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
struct Quat {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

impl Quat {
    const IDENTITY: Quat = Quat {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    };
}

impl From<[f64; 4]> for Quat {
    fn from([x, y, z, w]: [f64; 4]) -> Self {
        Quat { x, y, z, w }
    }
}

impl From<UnitQuaternion<f64>> for Quat {
    fn from(q: UnitQuaternion<f64>) -> Self {
        Quat {
            x: q.i,
            y: q.j,
            z: q.k,
            w: q.w,
        }
    }
}

/// `foxglove.Color`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
struct Rgba {
    r: f64,
    g: f64,
    b: f64,
    a: f64,
}

impl Rgba {
    const fn new(r: f64, g: f64, b: f64, a: f64) -> Self {
        Rgba { r, g, b, a }
    }
}

/// `foxglove.Pose`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
struct Pose {
    position: Vec3,
    orientation: Quat,
}

impl Pose {
    const IDENTITY: Pose = Pose {
        position: Vec3 {
            x: 0.0,
            y: 0.0,
            z: 0.0,
        },
        orientation: Quat::IDENTITY,
    };

    fn at(position_m: [f64; 3]) -> Self {
        Pose {
            position: Vec3::from(position_m),
            orientation: Quat::IDENTITY,
        }
    }
}

/// `foxglove.KeyValuePair`.
#[derive(Debug, Clone, Serialize)]
struct KeyValue {
    key: String,
    value: String,
}

impl KeyValue {
    fn new(key: &str, value: &str) -> Self {
        KeyValue {
            key: key.to_owned(),
            value: value.to_owned(),
        }
    }
}

/// `foxglove.ArrowPrimitive`.
#[derive(Debug, Clone, Copy, Serialize)]
struct Arrow {
    pose: Pose,
    shaft_length: f64,
    shaft_diameter: f64,
    head_length: f64,
    head_diameter: f64,
    color: Rgba,
}

impl Arrow {
    /// The arrow of `force_n` (in the arrow's frame) from `point_m`: `|F| / n_per_m` long,
    /// along the force (Foxglove's arrow points along its pose's x axis), as thick as suits
    /// an engine of `engine_size_m`.
    fn of_force(
        point_m: [f64; 3],
        force_n: Vector3<f64>,
        n_per_m: f64,
        engine_size_m: f64,
    ) -> Self {
        let length_m = force_n.norm() / n_per_m;
        let orientation = if length_m > 0.0 {
            UnitQuaternion::rotation_between(&Vector3::x(), &force_n).unwrap_or_else(|| {
                // Exactly against x: any half turn about an axis normal to x.
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
            })
        } else {
            UnitQuaternion::identity()
        };
        let head_length = (0.25 * length_m).min(0.06 * engine_size_m);
        Arrow {
            pose: Pose {
                position: Vec3::from(point_m),
                orientation: Quat::from(orientation),
            },
            shaft_length: length_m - head_length,
            shaft_diameter: 0.015 * engine_size_m,
            head_length,
            head_diameter: 0.04 * engine_size_m,
            color: ARROW_COLOR,
        }
    }
}

/// `foxglove.CubePrimitive`.
#[derive(Debug, Clone, Copy, Serialize)]
struct Cube {
    pose: Pose,
    size: Vec3,
    color: Rgba,
}

/// `foxglove.SpherePrimitive`.
#[derive(Debug, Clone, Copy, Serialize)]
struct Sphere {
    pose: Pose,
    size: Vec3,
    color: Rgba,
}

impl Sphere {
    fn at(center_m: [f64; 3], diameter_m: f64, color: Rgba) -> Self {
        Sphere {
            pose: Pose::at(center_m),
            size: Vec3::from([diameter_m; 3]),
            color,
        }
    }
}

/// `foxglove.LineType` `LINE_STRIP`: connected segments 0-1, 1-2, ...
const LINE_STRIP: u8 = 0;

/// `foxglove.LinePrimitive`.
#[derive(Debug, Clone, Serialize)]
struct Line {
    #[serde(rename = "type")]
    line_type: u8,
    pose: Pose,
    thickness: f64,
    scale_invariant: bool,
    points: Vec<Vec3>,
    color: Rgba,
    colors: Vec<Rgba>,
    indices: Empty,
}

/// `foxglove.TextPrimitive`.
#[derive(Debug, Clone, Serialize)]
struct Text {
    pose: Pose,
    billboard: bool,
    font_size: f64,
    scale_invariant: bool,
    color: Rgba,
    text: String,
}

impl Text {
    /// A label at `position_m` that faces the camera, 14 px high.
    fn at(position_m: [f64; 3], text: String) -> Self {
        Text {
            pose: Pose::at(position_m),
            billboard: true,
            font_size: 14.0,
            scale_invariant: true,
            color: TEXT_COLOR,
            text,
        }
    }
}

// --- Foxglove schemas ---

/// A nested object schema whose properties are all required.
fn record_schema(title: &str, description: &str, properties: &[(&str, Value)]) -> Value {
    let required: Vec<&str> = properties.iter().map(|(name, _)| *name).collect();
    let properties: serde_json::Map<String, Value> = properties
        .iter()
        .map(|(name, schema)| ((*name).to_owned(), schema.clone()))
        .collect();
    json!({
        "title": title,
        "description": description,
        "type": "object",
        "properties": properties,
        "required": required,
    })
}

/// A property of `type_name` (`string`, `boolean`, ...).
fn typed(type_name: &str, description: &str) -> Value {
    json!({ "type": type_name, "description": description })
}

/// An array property of `items`.
fn array_of(items: Value, description: &str) -> Value {
    json!({ "type": "array", "items": items, "description": description })
}

/// `time` and `duration` (`signed`: seconds may be negative).
fn time_schema(title: &str, signed: bool, description: &str) -> Value {
    let mut sec = json!({ "type": "integer", "description": "whole seconds" });
    if !signed {
        sec["minimum"] = json!(0);
    }
    let mut schema = record_schema(
        title,
        description,
        &[
            ("sec", sec),
            (
                "nsec",
                json!({
                    "type": "integer",
                    "minimum": 0,
                    "maximum": 999_999_999,
                    "description": "nanoseconds past the whole seconds",
                }),
            ),
        ],
    );
    // Foxglove's own schemas do not require the parts of a time.
    if let Some(object) = schema.as_object_mut() {
        object.remove("required");
    }
    schema
}

/// `foxglove.Vector3` (or `foxglove.Point3`, `title`).
fn vector3_schema(title: &str, description: &str) -> Value {
    record_schema(
        title,
        description,
        &[
            ("x", number("x coordinate")),
            ("y", number("y coordinate")),
            ("z", number("z coordinate")),
        ],
    )
}

fn quaternion_schema(description: &str) -> Value {
    record_schema(
        "foxglove.Quaternion",
        description,
        &[
            ("x", number("x value")),
            ("y", number("y value")),
            ("z", number("z value")),
            ("w", number("w value")),
        ],
    )
}

fn color_schema(description: &str) -> Value {
    record_schema(
        "foxglove.Color",
        description,
        &[
            ("r", number("red value between 0 and 1")),
            ("g", number("green value between 0 and 1")),
            ("b", number("blue value between 0 and 1")),
            ("a", number("alpha value between 0 and 1")),
        ],
    )
}

fn pose_schema(description: &str) -> Value {
    record_schema(
        "foxglove.Pose",
        description,
        &[
            (
                "position",
                vector3_schema("foxglove.Vector3", "position in 3D space, m"),
            ),
            ("orientation", quaternion_schema("orientation in 3D space")),
        ],
    )
}

/// `foxglove.FrameTransform`.
fn frame_transform_schema() -> Value {
    record_schema(
        "foxglove.FrameTransform",
        "the position and orientation of a child frame in its parent frame",
        &[
            (
                "timestamp",
                time_schema("time", false, "timestamp of the transform"),
            ),
            (
                "parent_frame_id",
                typed("string", "name of the parent frame"),
            ),
            ("child_frame_id", typed("string", "name of the child frame")),
            (
                "translation",
                vector3_schema(
                    "foxglove.Vector3",
                    "position of the child frame's origin in the parent frame, m",
                ),
            ),
            (
                "rotation",
                quaternion_schema("orientation of the child frame in the parent frame"),
            ),
        ],
    )
}

/// `foxglove.FrameTransforms`.
fn frame_transforms_schema() -> Value {
    object_schema(
        "foxglove.FrameTransforms",
        "transforms between reference frames (mountsim: the engine and receiver frames in \
         world, their displacements times the display gain)",
        &[(
            "transforms",
            array_of(frame_transform_schema(), "array of transforms"),
        )],
    )
}

/// The pose, size and colour of a cube or sphere (`foxglove.CubePrimitive`, ...).
fn solid_schema(title: &str, description: &str, size: &str) -> Value {
    record_schema(
        title,
        description,
        &[
            (
                "pose",
                pose_schema("position of the centre and orientation"),
            ),
            ("size", vector3_schema("foxglove.Vector3", size)),
            ("color", color_schema("colour")),
        ],
    )
}

/// `foxglove.SceneEntity`.
fn scene_entity_schema() -> Value {
    let point = vector3_schema("foxglove.Point3", "a point in 3D space, m");
    let index = json!({ "type": "integer", "minimum": 0, "description": "index into points" });
    let arrow = record_schema(
        "foxglove.ArrowPrimitive",
        "an arrow",
        &[
            (
                "pose",
                pose_schema("position of the tail; the arrow points along the pose's x axis"),
            ),
            ("shaft_length", number("length of the shaft, m")),
            ("shaft_diameter", number("diameter of the shaft, m")),
            ("head_length", number("length of the head, m")),
            ("head_diameter", number("diameter of the head, m")),
            ("color", color_schema("colour of the arrow")),
        ],
    );
    let cube = solid_schema(
        "foxglove.CubePrimitive",
        "a cube or rectangular prism",
        "size along each axis, m",
    );
    let sphere = solid_schema(
        "foxglove.SpherePrimitive",
        "a sphere or ellipsoid",
        "diameter along each axis, m",
    );
    let cylinder = record_schema(
        "foxglove.CylinderPrimitive",
        "a cylinder, cone or truncated cone",
        &[
            (
                "pose",
                pose_schema("position of the centre and orientation"),
            ),
            (
                "size",
                vector3_schema("foxglove.Vector3", "size of the bounding box, m"),
            ),
            ("bottom_scale", number("0-1, diameter of the bottom face")),
            ("top_scale", number("0-1, diameter of the top face")),
            ("color", color_schema("colour")),
        ],
    );
    let line_type = json!({
        "title": "foxglove.LineType",
        "description": "how the points are joined",
        "oneOf": [
            { "title": "LINE_STRIP", "const": 0, "description": "0-1, 1-2, ..., (n-1)-n" },
            { "title": "LINE_LOOP", "const": 1, "description": "0-1, 1-2, ..., (n-1)-n, n-0" },
            { "title": "LINE_LIST", "const": 2, "description": "0-1, 2-3, 4-5, ..." },
        ],
    });
    let line = record_schema(
        "foxglove.LinePrimitive",
        "points joined by lines",
        &[
            ("type", line_type),
            ("pose", pose_schema("origin of the points")),
            ("thickness", number("line thickness, m or px")),
            (
                "scale_invariant",
                typed(
                    "boolean",
                    "whether the thickness is in screen pixels (true) or m",
                ),
            ),
            ("points", array_of(point.clone(), "points along the line")),
            (
                "color",
                color_schema("colour of the whole line, unless colors is not empty"),
            ),
            (
                "colors",
                array_of(
                    color_schema("colour of one point"),
                    "per-point colours, as many as points, or none",
                ),
            ),
            (
                "indices",
                array_of(index.clone(), "indices into points and colors, or none"),
            ),
        ],
    );
    let triangles = record_schema(
        "foxglove.TriangleListPrimitive",
        "a set of triangles",
        &[
            ("pose", pose_schema("origin of the triangles")),
            ("points", array_of(point, "vertices, three per triangle")),
            (
                "color",
                color_schema("colour of the whole set, unless colors is not empty"),
            ),
            (
                "colors",
                array_of(color_schema("colour of one vertex"), "per-vertex colours"),
            ),
            ("indices", array_of(index, "indices into points and colors")),
        ],
    );
    let text = record_schema(
        "foxglove.TextPrimitive",
        "a text label",
        &[
            (
                "pose",
                pose_schema("position of the centre of the text box"),
            ),
            (
                "billboard",
                typed("boolean", "whether the text always faces the camera"),
            ),
            ("font_size", number("font size, m or px")),
            (
                "scale_invariant",
                typed(
                    "boolean",
                    "whether font_size is in screen pixels (true) or m",
                ),
            ),
            ("color", color_schema("colour of the text")),
            ("text", typed("string", "the text")),
        ],
    );
    let model = record_schema(
        "foxglove.ModelPrimitive",
        "a 3D model file",
        &[
            ("pose", pose_schema("origin of the model")),
            (
                "scale",
                vector3_schema("foxglove.Vector3", "scale along each axis"),
            ),
            ("color", color_schema("solid colour, with override_color")),
            (
                "override_color",
                typed("boolean", "whether to draw the model in color"),
            ),
            ("url", typed("string", "URL of the model, or empty")),
            ("media_type", typed("string", "media type of data")),
            (
                "data",
                json!({
                    "type": "string",
                    "contentEncoding": "base64",
                    "description": "the model file, base64, when url is empty",
                }),
            ),
        ],
    );
    let key_value = record_schema(
        "foxglove.KeyValuePair",
        "a key and its value",
        &[
            ("key", typed("string", "key")),
            ("value", typed("string", "value")),
        ],
    );
    record_schema(
        "foxglove.SceneEntity",
        "a visual element of the 3D scene, made of primitives in one frame",
        &[
            (
                "timestamp",
                time_schema("time", false, "timestamp of the entity"),
            ),
            ("frame_id", typed("string", "frame of reference")),
            (
                "id",
                typed(
                    "string",
                    "identifier; replaces any earlier entity with the same id",
                ),
            ),
            (
                "lifetime",
                time_schema(
                    "duration",
                    true,
                    "time after timestamp when the entity is removed; 0: until replaced",
                ),
            ),
            (
                "frame_locked",
                typed(
                    "boolean",
                    "whether the entity follows its frame as it moves",
                ),
            ),
            ("metadata", array_of(key_value, "metadata, unique keys")),
            ("arrows", array_of(arrow, "arrow primitives")),
            ("cubes", array_of(cube, "cube primitives")),
            ("spheres", array_of(sphere, "sphere primitives")),
            ("cylinders", array_of(cylinder, "cylinder primitives")),
            ("lines", array_of(line, "line primitives")),
            ("triangles", array_of(triangles, "triangle list primitives")),
            ("texts", array_of(text, "text primitives")),
            ("models", array_of(model, "model primitives")),
        ],
    )
}

/// `foxglove.SceneUpdate`.
fn scene_update_schema() -> Value {
    let deletion_type = json!({
        "title": "foxglove.SceneEntityDeletionType",
        "description": "which entities to delete",
        "oneOf": [
            { "title": "MATCHING_ID", "const": 0, "description": "the entity with id" },
            { "title": "ALL", "const": 1, "description": "all entities" },
        ],
    });
    let deletion = record_schema(
        "foxglove.SceneEntityDeletion",
        "removes entities published before",
        &[
            (
                "timestamp",
                time_schema(
                    "time",
                    false,
                    "only matching entities before it are deleted",
                ),
            ),
            ("type", deletion_type),
            ("id", typed("string", "the id to match, for MATCHING_ID")),
        ],
    );
    object_schema(
        "foxglove.SceneUpdate",
        "an update of the entities of a 3D scene (mountsim: the bodies, mounts and rotor \
         forces; see the channel's display_gain and force_n_per_m)",
        &[
            ("deletions", array_of(deletion, "entities to delete")),
            (
                "entities",
                array_of(scene_entity_schema(), "entities to add or replace"),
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
    fn foxglove_times_split_the_log_time() {
        assert_eq!(Time::of_ns(0), Time { sec: 0, nsec: 0 });
        assert_eq!(
            Time::of_ns(12_345_678_901),
            Time {
                sec: 12,
                nsec: 345_678_901
            }
        );
    }

    #[test]
    fn foxglove_schemas_type_and_describe_every_property() {
        fn walk(schema: &Value, at: &str) {
            assert!(schema["description"].is_string(), "{at}");
            assert!(
                schema["type"].is_string() || schema["oneOf"].is_array(),
                "{at}"
            );
            if let Some(properties) = schema["properties"].as_object() {
                for (name, property) in properties {
                    walk(property, &format!("{at}.{name}"));
                }
            }
            if schema["items"].is_object() {
                walk(&schema["items"], &format!("{at}[]"));
            }
        }
        for schema in [frame_transforms_schema(), scene_update_schema()] {
            assert_eq!(schema["$schema"], JSON_SCHEMA_DIALECT);
            walk(&schema, schema["title"].as_str().unwrap_or_default());
        }
    }

    #[test]
    fn schemas_require_every_property() {
        // The one optional property: a mount's snubber force, present only on the channels
        // of mounts with a snubber.
        let optional = ["snubber_force_n"];
        for schema in [
            body_schema(),
            transmitted_schema(),
            rotors_schema(),
            nodes_schema(),
        ] {
            let properties = schema["properties"].as_object().expect("properties");
            let required = schema["required"].as_array().expect("required");
            let declared_optional = properties
                .keys()
                .filter(|name| optional.contains(&name.as_str()))
                .count();
            assert_eq!(properties.len(), required.len() + declared_optional);
            for (name, property) in properties {
                if !optional.contains(&name.as_str()) {
                    assert!(required.iter().any(|r| r == name), "{name}");
                } else {
                    assert!(!required.iter().any(|r| r == name), "{name} is optional");
                }
                assert!(property["type"].is_string(), "{name}");
                assert!(property["description"].is_string(), "{name}");
            }
        }
    }
}
