//! The Rerun recorder: a run as a Rerun recording, saved to an `.rrd` file or streamed to a
//! Rerun viewer (spawned, or already listening).
//!
//! # Timelines
//!
//! Everything that changes during the run is on the `sim_time` timeline: a duration, the
//! simulated time since the start of the run, s. The wall-clock `log_time` timeline that Rerun
//! adds by default is turned off, since it says nothing about the simulation and would make
//! two recordings of the same run differ. The band diagram of
//! [`RerunRecorder::log_band_diagram`] is on a `frequency_index` sequence timeline of its own.
//!
//! # Entities
//!
//! All vectors are in the world frame (right-handed, z up), in SI units. The entity tree
//! reads by body and by mount.
//!
//! | entity                              | archetype         | what |
//! |-------------------------------------|-------------------|------|
//! | `world`                             | `ViewCoordinates` | right-handed, z up; static |
//! | `world/engine`                      | `Transform3D`     | the engine's displayed pose (see *Display gain*) |
//! | `world/engine/box`                  | `Boxes3D`         | the engine block about its centre of mass ([`SceneGeometry`]); static |
//! | `world/engine/center_of_mass`       | `Points3D`        | static |
//! | `world/engine/label`                | `Points3D`        | the body's name and display gain, on the middle of the box's top face (the receiver's: its bottom face); static |
//! | `world/engine/attachments`          | `Points3D`        | the mounts' engine points, labelled; static |
//! | `world/engine/rotors/<rotor>`       | `Arrows3D`        | the rotor's force, from its point, at [`SceneGeometry::force_n_per_m`] |
//! | `world/receiver`, `.../box`, `.../center_of_mass`, `.../label`, `.../attachments` | | the same for the receiver, when it is a body |
//! | `world/ground/attachments`          | `Points3D`        | the mounts' bottom points, when the receiver is fixed; static |
//! | `world/mounts/<mount>`              | `LineStrips3D`    | the mount from its engine point to its receiver point, through its chain nodes when they are recorded |
//! | `world/mounts/<mount>/nodes`        | `Points3D`        | the chain nodes, coloured by their segment's material; only with node displacements |
//! | `mounts/<mount>/transmitted`        | `Scalars`         | the mount's transmitted acceleration, m/s^2 |
//! | `mounts/<mount>/bottom_force`       | `Scalars`         | the force in the mount's bottom spring, N |
//! | `mounts/<mount>/contacts`           | `TextLog`         | each snubber contact event at its time: side, engage or release, penetration rate, and at release the peak force and duration |
//! | `mounts/<mount>/snubber_force`      | `Scalars`         | the snubber's contact force along the compression (compression stop positive, rebound stop negative, zero while open), N; mounts with a snubber only |
//! | `engine/acceleration/{x,y,z}`       | `Scalars`         | the engine's centre-of-mass acceleration, m/s^2 |
//! | `receiver/acceleration/{x,y,z}`     | `Scalars`         | the receiver's, when it is a body, m/s^2 |
//! | `crank/rpm`, `crank/angle_deg`      | `Scalars`         | the crank speed, rev/min, and angle, degrees in [0, 360) |
//! | `scene`                             | `TextDocument`    | the scene file's text as given; static |
//! | `mountsim`                          | `TextDocument`    | version, scene path, recording rate, duration, the display scales and the mounts' chains; static |
//! | `run`                               | `TextDocument`    | how the run ended, with the summary metrics of a completed run; static, logged by [`Recorder::finish`] |
//! | `bands/alpha`, `bands/frequency_hz` | `Scalars`         | see [`RerunRecorder::log_band_diagram`] |
//!
//! Each scalar series also carries a static `SeriesLines` with its name and unit. No entity
//! has a component both static and on `sim_time`: static data would hide the temporal data
//! of the same component at every time. Without a [`SceneGeometry`] in the options, only the
//! time series and the documents are logged.
//!
//! # Layout
//!
//! Every recording carries a blueprint ([`blueprint`]): a large 3D view of the engine on its
//! mounts beside one plot of all the transmitted accelerations, the engine's acceleration,
//! the crank speed and angle, the snubbers' contact forces (when a mount has a snubber), and
//! the run's summary, so that the viewer opens on the same
//! layout every time, with no clicks.
//!
//! # Rates
//!
//! The time series are kept at every recorded sample. They are buffered and sent in columns
//! ([`FLUSH_ROWS`] samples per chunk, and the rest at the end), which costs far less than
//! one logged row per sample. The 3D view (poses, force arrows, mounts) is logged at
//! every [`POSE_DECIMATION`]-th sample only: it is for looking at, and the viewer would
//! draw no more anyway.
//!
//! # Display gain
//!
//! The bodies move by micrometres, invisible next to boxes of decimetres. The displayed pose
//! of a body is therefore `p0 + g (p - p0)`, with `p0` its position at the first recorded
//! sample and `g` = [`RerunOptions::display_gain`]; the orientation is shown as it is. A
//! mount's ends follow the displayed poses of its bodies; its chain nodes sit between them
//! at their rest fractions, moved along the axis by `g` times their own deformation (their
//! displacement since the first sample less the straight line between the ends'). The time
//! series are never scaled. The gain and the arrows' scale are stated in the `mountsim`
//! document and in the bodies' labels.
//!
//! # Finishing
//!
//! The `.rrd` footer (the index of the file's chunks) is written when the file sink is
//! closed. [`Recorder::finish`] sends the buffered series and the outcome, waits until
//! everything has reached the sink and closes it, so the file is complete when `finish`
//! returns; later calls do nothing (finish) or fail with an error (record). A recorder
//! dropped unfinished closes its sink too, but loses the series still buffered.

use std::path::{Path, PathBuf};
use std::time::Duration;

use rerun::{
    Arrows3D, Boxes3D, EntityPath, EntityPathPart, LineStrips3D, MediaType, Points3D, Quaternion,
    RecordingStream, RecordingStreamBuilder, Scalars, SeriesLines, TextDocument, TextLog,
    TextLogLevel, TimeColumn, Transform3D, ViewCoordinates,
};

use crate::record::geometry::SceneGeometry;

use crate::error::{Error, Result};
use crate::record::rrd_file::{self, RrdFileHandle};
use crate::record::{
    BodySample, ContactEvent, ContactPhase, Recorder, RunInfo, RunOutcome, Sample,
};

/// How long `finish` waits for a viewer to take what was logged, and for the connection to
/// close: a viewer that went away or stopped reading cannot hold the run longer than this.
pub const VIEWER_FLUSH_TIMEOUT: Duration = Duration::from_secs(10);

/// How long `connect` and `spawn` wait for a viewer to accept connections.
pub const VIEWER_CONNECT_TIMEOUT: Duration = Duration::from_secs(3);

/// The application id of every recording.
const APPLICATION_ID: &str = "mountsim";

/// The simulated-time timeline (a duration, s).
const SIM_TIME: &str = "sim_time";

/// The sequence timeline of the band diagram.
const FREQUENCY_INDEX: &str = "frequency_index";

/// The number of buffered samples at which the time series are sent.
pub const FLUSH_ROWS: usize = 1000;

/// The 3D view is logged at every this many samples (from the first).
pub const POSE_DECIMATION: u64 = 10;

/// Options of the Rerun recorder.
#[derive(Debug, Clone, PartialEq)]
pub struct RerunOptions {
    /// Factor applied to the bodies' displacements from their first recorded pose, and to the
    /// mounts' node deformations, in the 3D view only (see the module documentation).
    /// Unitless; default 1.0 (true scale).
    pub display_gain: f64,
    /// What to draw in the 3D view; `None` logs no 3D entities.
    pub geometry: Option<SceneGeometry>,
}

impl Default for RerunOptions {
    fn default() -> Self {
        Self {
            display_gain: 1.0,
            geometry: None,
        }
    }
}

/// A [`Recorder`] that logs the run to Rerun (see the module documentation for the entities).
pub struct RerunRecorder {
    /// The file, or a stand-in such as `<rerun spawn>`, for error messages.
    target: PathBuf,
    /// How to draw.
    options: RerunOptions,
    /// The stream; `None` once finished.
    stream: Option<RecordingStream>,
    /// What `start` learnt and the buffers; `None` before `start`.
    run: Option<RunState>,
    /// The `.rrd` file being written, when saving.
    file: Option<RrdFileHandle>,
    /// Whether `finish` completed the file (saving) or delivered everything (viewer).
    complete: bool,
    /// What went wrong with a viewer without failing the run (it went away, say).
    warnings: Vec<String>,
}

/// The per-run state.
#[derive(Debug)]
struct RunState {
    /// `mounts/<mount>/transmitted`, in the scene's order.
    transmitted_paths: Vec<EntityPath>,
    /// `mounts/<mount>/bottom_force`, in the scene's order.
    force_paths: Vec<EntityPath>,
    /// `mounts/<mount>/snubber_force`, in the scene's order.
    snubber_paths: Vec<EntityPath>,
    /// Whether each mount has a snubber, from the first sample (the run info does not say;
    /// the samples do, and every later sample must say the same).
    snubber_named: Vec<bool>,
    /// The rotor names.
    rotor_names: Vec<String>,
    /// The mount names.
    mount_names: Vec<String>,
    /// Each mount's node displacements at the first sample that carried them, m.
    nodes_origin_m: Option<Vec<Vec<f64>>>,
    /// The number of rotor forces each sample carries.
    rotor_count: usize,
    /// Whether each sample carries a receiver.
    receiver_is_body: bool,
    /// The engine's position at the first sample, m.
    engine_origin_m: Option<[f64; 3]>,
    /// The receiver's position at the first sample, m.
    receiver_origin_m: Option<[f64; 3]>,
    /// The number of samples recorded so far.
    sample_count: u64,
    /// The samples not yet sent.
    series: SeriesBuffer,
}

/// The time series of the samples not yet sent, one column each.
#[derive(Debug, Default)]
struct SeriesBuffer {
    time_s: Vec<f64>,
    /// One column per mount.
    transmitted_m_s2: Vec<Vec<f64>>,
    /// One column per mount.
    bottom_force_n: Vec<Vec<f64>>,
    /// One column per mount; empty for a mount without a snubber.
    snubber_force_n: Vec<Vec<f64>>,
    /// x, y, z.
    engine_acceleration_m_s2: [Vec<f64>; 3],
    /// x, y, z; empty for a fixed receiver.
    receiver_acceleration_m_s2: [Vec<f64>; 3],
    rpm: Vec<f64>,
    crank_angle_deg: Vec<f64>,
}

impl SeriesBuffer {
    fn new(mount_count: usize) -> Self {
        Self {
            time_s: Vec::with_capacity(FLUSH_ROWS),
            transmitted_m_s2: (0..mount_count)
                .map(|_| Vec::with_capacity(FLUSH_ROWS))
                .collect(),
            bottom_force_n: (0..mount_count)
                .map(|_| Vec::with_capacity(FLUSH_ROWS))
                .collect(),
            snubber_force_n: (0..mount_count).map(|_| Vec::new()).collect(),
            engine_acceleration_m_s2: std::array::from_fn(|_| Vec::with_capacity(FLUSH_ROWS)),
            receiver_acceleration_m_s2: std::array::from_fn(|_| Vec::new()),
            rpm: Vec::with_capacity(FLUSH_ROWS),
            crank_angle_deg: Vec::with_capacity(FLUSH_ROWS),
        }
    }

    fn len(&self) -> usize {
        self.time_s.len()
    }

    fn push(&mut self, sample: &Sample<'_>) {
        self.time_s.push(sample.time_s);
        for (column, mount) in self.transmitted_m_s2.iter_mut().zip(sample.mounts) {
            column.push(mount.transmitted_acceleration_m_s2);
        }
        for (column, mount) in self.bottom_force_n.iter_mut().zip(sample.mounts) {
            column.push(mount.bottom_force_n);
        }
        for (column, mount) in self.snubber_force_n.iter_mut().zip(sample.mounts) {
            if let Some(f) = mount.snubber_force_n {
                column.push(f);
            }
        }
        if let Some(receiver) = &sample.receiver {
            for (column, a) in self
                .receiver_acceleration_m_s2
                .iter_mut()
                .zip(receiver.linear_acceleration_m_s2)
            {
                column.push(a);
            }
        }
        self.crank_angle_deg.push(
            sample
                .crank_angle_rad
                .rem_euclid(std::f64::consts::TAU)
                .to_degrees(),
        );
        for (column, a) in self
            .engine_acceleration_m_s2
            .iter_mut()
            .zip(sample.engine.linear_acceleration_m_s2)
        {
            column.push(a);
        }
        self.rpm.push(sample.rpm);
    }

    fn clear(&mut self) {
        self.time_s.clear();
        self.transmitted_m_s2.iter_mut().for_each(Vec::clear);
        self.bottom_force_n.iter_mut().for_each(Vec::clear);
        self.snubber_force_n.iter_mut().for_each(Vec::clear);
        self.engine_acceleration_m_s2
            .iter_mut()
            .for_each(Vec::clear);
        self.receiver_acceleration_m_s2
            .iter_mut()
            .for_each(Vec::clear);
        self.rpm.clear();
        self.crank_angle_deg.clear();
    }
}

impl RerunRecorder {
    /// Creates (or truncates) the `.rrd` file at `path`. The caller has decided already that
    /// the file may be written.
    pub fn save(path: &Path, options: RerunOptions) -> Result<Self> {
        Self::save_named(path, path, options)
    }

    /// Writes the `.rrd` file at `write_path`, naming `name` in errors (the target of a
    /// temporary file being written). Every write error is reported ([`rrd_file`]).
    pub fn save_named(write_path: &Path, name: &Path, options: RerunOptions) -> Result<Self> {
        let (sink, handle) = rrd_file::create(write_path).map_err(|e| write_error(name, e))?;
        let stream = builder().buffered().map_err(|e| write_error(name, e))?;
        stream.set_sink(Box::new(sink));
        let mut recorder = Self::new(name.to_path_buf(), options, stream);
        recorder.file = Some(handle);
        Ok(recorder)
    }

    /// Spawns a Rerun viewer (the `rerun` executable on `PATH`), or uses the one already
    /// listening on the default port, and streams the run to it. Fails within
    /// [`VIEWER_CONNECT_TIMEOUT`] if no viewer starts listening.
    pub fn spawn(options: RerunOptions) -> Result<Self> {
        let target = PathBuf::from("<rerun spawn>");
        let stream = builder().spawn().map_err(|e| write_error(&target, e))?;
        if let Err(reason) = wait_for_listener(DEFAULT_VIEWER_ADDRESS, VIEWER_CONNECT_TIMEOUT) {
            return Err(write_error(
                &target,
                format!("the viewer started but {reason}"),
            ));
        }
        Ok(Self::new(target, options, stream))
    }

    /// Streams the run to a Rerun viewer listening at `addr`: `host:port` (as
    /// `rerun+http://host:port/proxy`) or a full `rerun+http://…/proxy` URL; `None` for the
    /// default, `rerun+http://127.0.0.1:9876/proxy`.
    pub fn connect(addr: Option<&str>, options: RerunOptions) -> Result<Self> {
        let url = match addr {
            Some(a) if a.contains("://") => a.to_owned(),
            Some(a) => format!("rerun+http://{a}/proxy"),
            None => format!("rerun+http://{DEFAULT_VIEWER_ADDRESS}/proxy"),
        };
        let target = match addr {
            Some(_) => PathBuf::from(format!("<rerun {url}>")),
            None => PathBuf::from("<rerun connect>"),
        };
        // Rerun's client retries a connection forever and blocks the logging once its queue
        // is full, so a viewer that is not there would hang the run: ask first, before a
        // stream exists (dropping an unconnected one waits for its own connect timeout).
        if let Err(reason) = wait_for_listener(&host_port(&url), VIEWER_CONNECT_TIMEOUT) {
            return Err(write_error(
                &target,
                format!("{reason} (start a viewer with `rerun`, or save the recording with --rerun save=FILE.rrd)"),
            ));
        }
        let stream = builder()
            .connect_grpc_opts(url)
            .map_err(|e| write_error(&target, e))?;
        Ok(Self::new(target, options, stream))
    }

    /// Whether `finish` completed the file, or delivered everything to the viewer.
    pub fn is_complete(&self) -> bool {
        self.complete
    }

    /// What went wrong with a viewer without failing the run.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The recorder around a fresh stream.
    fn new(target: PathBuf, options: RerunOptions, stream: RecordingStream) -> Self {
        // Wall-clock time says nothing about the simulation (module documentation).
        stream.set_log_time_enabled(false);
        Self {
            target,
            options,
            stream: Some(stream),
            run: None,
            file: None,
            complete: false,
            warnings: Vec::new(),
        }
    }

    /// The file being written, or a stand-in such as `<rerun spawn>` for a viewer.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Logs a band diagram: `alpha[i]` (the attenuation per cell, Np) at `frequencies_hz[i]`,
    /// Hz.
    ///
    /// Rerun plots scalars against a timeline, and a timeline is a sequence, a duration or a
    /// timestamp, not an arbitrary frequency axis. So both are logged on the sequence timeline
    /// `frequency_index` (`i`): `alpha` as `bands/alpha`, the frequencies as
    /// `bands/frequency_hz`, which tells the index's frequency in the plot next to it. The
    /// two slices must have the same length. Callable at any time before
    /// [`Recorder::finish`].
    pub fn log_band_diagram(&self, frequencies_hz: &[f64], alpha: &[f64]) -> Result<()> {
        if frequencies_hz.len() != alpha.len() {
            return Err(self.error(format!(
                "band diagram: {} frequencies but {} values of alpha",
                frequencies_hz.len(),
                alpha.len()
            )));
        }
        let stream = self.stream()?;
        let index = || {
            TimeColumn::new_sequence(FREQUENCY_INDEX, (0..frequencies_hz.len()).map(|i| i as i64))
        };
        self.log_series_style(stream, "bands/alpha", "alpha [Np per cell]")?;
        self.log_series_style(stream, "bands/frequency_hz", "frequency [Hz]")?;
        self.send_scalars(stream, "bands/alpha", index(), alpha)?;
        self.send_scalars(stream, "bands/frequency_hz", index(), frequencies_hz)
    }

    /// A write error naming this recorder's target.
    fn error(&self, reason: impl std::fmt::Display) -> Error {
        write_error(&self.target, reason)
    }

    /// The open stream, or an error once finished.
    fn stream(&self) -> Result<&RecordingStream> {
        self.stream
            .as_ref()
            .ok_or_else(|| self.error("the recording is already finished"))
    }

    /// Sends one scalar column on `entity`.
    fn send_scalars(
        &self,
        stream: &RecordingStream,
        entity: impl Into<EntityPath>,
        index: TimeColumn,
        values: &[f64],
    ) -> Result<()> {
        let columns = Scalars::new(values.iter().copied())
            .columns_of_unit_batches()
            .map_err(|e| self.error(e))?;
        stream
            .send_columns(entity, [index], columns)
            .map_err(|e| self.error(e))
    }

    /// Logs the static name of the series on `entity`.
    fn log_series_style(
        &self,
        stream: &RecordingStream,
        entity: impl Into<EntityPath>,
        name: &str,
    ) -> Result<()> {
        stream
            .log_static(entity, &SeriesLines::new().with_names([name]))
            .map_err(|e| self.error(e))
    }

    /// Sends the buffered time series and empties the buffer (also when sending fails, so
    /// that a failure cannot grow it without bound).
    fn flush_series(&self, stream: &RecordingStream, run: &mut RunState) -> Result<()> {
        let series = &run.series;
        if series.len() == 0 {
            return Ok(());
        }
        let index = TimeColumn::new_duration_secs(SIM_TIME, series.time_s.iter().copied());
        let mut result = Ok(());
        let mut send = |entity: EntityPath, column: &[f64]| {
            if result.is_ok() && !column.is_empty() {
                result = self.send_scalars(stream, entity, index.clone(), column);
            }
        };
        for (path, column) in run.transmitted_paths.iter().zip(&series.transmitted_m_s2) {
            send(path.clone(), column);
        }
        for (path, column) in run.force_paths.iter().zip(&series.bottom_force_n) {
            send(path.clone(), column);
        }
        for (path, column) in run.snubber_paths.iter().zip(&series.snubber_force_n) {
            send(path.clone(), column);
        }
        for (axis, column) in ["x", "y", "z"].iter().zip(&series.engine_acceleration_m_s2) {
            send(format!("engine/acceleration/{axis}").into(), column);
        }
        for (axis, column) in ["x", "y", "z"]
            .iter()
            .zip(&series.receiver_acceleration_m_s2)
        {
            send(format!("receiver/acceleration/{axis}").into(), column);
        }
        send("crank/rpm".into(), &series.rpm);
        send("crank/angle_deg".into(), &series.crank_angle_deg);
        run.series.clear();
        result
    }

    /// Logs the static entities of the run.
    fn log_start(&self, stream: &RecordingStream, info: &RunInfo) -> Result<()> {
        let err = |e: rerun::RecordingStreamError| self.error(e);
        stream
            .send_recording_name(info.scene_path.clone())
            .map_err(err)?;
        blueprint(info)
            .send(stream, Default::default())
            .map_err(err)?;
        stream
            .log_static("world", &ViewCoordinates::RIGHT_HAND_Z_UP())
            .map_err(err)?;
        if let Some(geometry) = &self.options.geometry {
            self.log_geometry(stream, geometry)?;
        }
        stream
            .log_static(
                "scene",
                &TextDocument::new(info.scene_text.clone())
                    .with_media_type(MediaType::plain_text()),
            )
            .map_err(err)?;
        stream
            .log_static(
                "mountsim",
                &TextDocument::new(metadata_markdown(info, &self.options))
                    .with_media_type(MediaType::markdown()),
            )
            .map_err(err)?;

        for (path, name) in transmitted_paths(info).into_iter().zip(&info.mount_names) {
            self.log_series_style(stream, path, &format!("{name} transmitted [m/s^2]"))?;
        }
        for (path, name) in force_paths(info).into_iter().zip(&info.mount_names) {
            self.log_series_style(stream, path, &format!("{name} bottom force [N]"))?;
        }
        for axis in ["x", "y", "z"] {
            self.log_series_style(
                stream,
                format!("engine/acceleration/{axis}"),
                &format!("engine a_{axis} [m/s^2]"),
            )?;
            if info.receiver_is_body {
                self.log_series_style(
                    stream,
                    format!("receiver/acceleration/{axis}"),
                    &format!("receiver a_{axis} [m/s^2]"),
                )?;
            }
        }
        self.log_series_style(stream, "crank/rpm", "crank speed [rpm]")?;
        self.log_series_style(stream, "crank/angle_deg", "crank angle [deg]")
    }

    /// Logs the bodies' boxes, centres of mass and attachment points (static).
    fn log_geometry(&self, stream: &RecordingStream, geometry: &SceneGeometry) -> Result<()> {
        let err = |e: rerun::RecordingStreamError| self.error(e);
        let gain = self.options.display_gain;
        let bodies = [
            (Some(&geometry.engine), [200u8, 80, 60]),
            (geometry.receiver.as_ref(), [110, 110, 130]),
        ];
        for (body, color) in bodies {
            let Some(body) = body else { continue };
            let base = format!("world/{}", body.name);
            stream
                .log_static(
                    format!("{base}/box"),
                    &Boxes3D::from_centers_and_half_sizes(
                        [f32s(body.center_of_mass_m)],
                        [f32s(body.half_sizes_m)],
                    )
                    .with_colors([color]),
                )
                .map_err(err)?;
            // The name sits on the box's top face (the engine) or its bottom face (the
            // receiver), not at its centre: the receiver's centre is below the engine's, and
            // the viewer drew the two labels over each other there.
            let mut at = body.center_of_mass_m;
            at[2] += if body.name == geometry.engine.name {
                body.half_sizes_m[2]
            } else {
                -body.half_sizes_m[2]
            };
            stream
                .log_static(
                    format!("{base}/label"),
                    &Points3D::new([f32s(at)])
                        .with_radii([0.004_f32])
                        .with_colors([color])
                        .with_labels([format!("{} (motion x{gain})", body.name)]),
                )
                .map_err(err)?;
            stream
                .log_static(
                    format!("{base}/center_of_mass"),
                    &Points3D::new([f32s(body.center_of_mass_m)])
                        .with_radii([0.012_f32])
                        .with_colors([[255u8, 255, 255]]),
                )
                .map_err(err)?;
            stream
                .log_static(
                    format!("{base}/attachments"),
                    // Unlabelled: the mounts that start there carry the names.
                    &Points3D::new(body.points_m.iter().map(|(_, p)| f32s(*p)))
                        .with_radii([0.01_f32])
                        .with_colors([[255u8, 200, 0]]),
                )
                .map_err(err)?;
        }
        if geometry.receiver.is_none() {
            stream
                .log_static(
                    "world/ground/attachments",
                    &Points3D::new(geometry.mounts.iter().map(|m| f32s(m.receiver_point_m)))
                        .with_radii([0.01_f32])
                        .with_colors([[255u8, 200, 0]]),
                )
                .map_err(err)?;
        }
        Ok(())
    }

    /// Logs the 3D view at `sample`.
    fn log_view(
        &self,
        stream: &RecordingStream,
        run: &RunState,
        sample: &Sample<'_>,
    ) -> Result<()> {
        let Some(geometry) = &self.options.geometry else {
            return Ok(());
        };
        let err = |e: rerun::RecordingStreamError| self.error(e);
        let gain = self.options.display_gain;
        stream.set_duration_secs(SIM_TIME, sample.time_s);

        let engine_origin_m = run.engine_origin_m.unwrap_or(sample.engine.position_m);
        let engine_rotation = unit_quaternion(sample.engine.orientation_xyzw);
        let engine_pose = displayed(&sample.engine, engine_origin_m, gain);
        stream
            .log("world/engine", &pose(&sample.engine, engine_origin_m, gain))
            .map_err(err)?;

        // The arrows are children of the engine, so they are drawn in the engine's frame:
        // the world-frame forces are rotated back by the engine's orientation.
        for ((name, force_n), rotor) in run
            .rotor_names
            .iter()
            .zip(sample.rotor_forces_n)
            .zip(&geometry.rotors)
        {
            let arrow_m =
                rotate(conjugate(engine_rotation), *force_n).map(|c| c / geometry.force_n_per_m);
            stream
                .log(
                    format!("world/engine/rotors/{name}"),
                    &Arrows3D::from_vectors([f32s(arrow_m)])
                        .with_origins([f32s(rotor.point_m)])
                        .with_colors([[0u8, 160, 255]])
                        .with_labels([name.clone()]),
                )
                .map_err(err)?;
        }

        let receiver_pose = match &sample.receiver {
            Some(receiver) => {
                let origin_m = run.receiver_origin_m.unwrap_or(receiver.position_m);
                stream
                    .log("world/receiver", &pose(receiver, origin_m, gain))
                    .map_err(err)?;
                Some(displayed(receiver, origin_m, gain))
            }
            None => None,
        };

        for (i, mount) in geometry.mounts.iter().enumerate() {
            let top = engine_pose.apply(mount.engine_point_m);
            let bottom = match &receiver_pose {
                Some(p) => p.apply(mount.receiver_point_m),
                None => mount.receiver_point_m,
            };
            let nodes = sample.node_displacements_m.get(i);
            let origin = run.nodes_origin_m.as_ref().and_then(|o| o.get(i));
            let points: Vec<[f64; 3]> = match (nodes, origin) {
                (Some(u), Some(u0)) if u.len() == mount.node_fractions.len() && u.len() >= 2 => {
                    let last = u.len() - 1;
                    let end_top = u[0] - u0[0];
                    let end_bottom = u[last] - u0[last];
                    mount
                        .node_fractions
                        .iter()
                        .enumerate()
                        .map(|(n, &s)| {
                            // The node's own deformation: its displacement less the line
                            // between the ends' (which the bodies' poses already show).
                            let own = (u[n] - u0[n]) - ((1.0 - s) * end_top + s * end_bottom);
                            std::array::from_fn(|k| {
                                top[k] + s * (bottom[k] - top[k]) + gain * own * mount.direction[k]
                            })
                        })
                        .collect()
                }
                _ => vec![top, bottom],
            };
            stream
                .log(
                    format!("world/mounts/{}", mount.name),
                    &LineStrips3D::new([points.iter().map(|p| f32s(*p)).collect::<Vec<_>>()])
                        .with_radii([0.004_f32])
                        .with_colors([[40u8, 40, 40]])
                        .with_labels([mount.name.clone()]),
                )
                .map_err(err)?;
            if points.len() > 2 {
                stream
                    .log(
                        format!("world/mounts/{}/nodes", mount.name),
                        &Points3D::new(points.iter().map(|p| f32s(*p)))
                            .with_radii([0.006_f32])
                            .with_colors(mount.node_materials.iter().map(|m| material_color(m))),
                    )
                    .map_err(err)?;
            }
        }
        Ok(())
    }

    /// The sample's lengths must match what `start` learnt; a mismatch is a bug of the caller,
    /// reported rather than logged as misleading data.
    fn check_sample(&self, run: &RunState, sample: &Sample<'_>) -> Result<()> {
        let counts = [
            (
                "mount samples",
                sample.mounts.len(),
                run.transmitted_paths.len(),
            ),
            ("rotor forces", sample.rotor_forces_n.len(), run.rotor_count),
        ];
        for (what, got, expected) in counts {
            if got != expected {
                return Err(self.error(format!(
                    "sample at t = {} s: {got} {what}, expected {expected}",
                    sample.time_s
                )));
            }
        }
        if sample.receiver.is_some() != run.receiver_is_body {
            return Err(self.error(format!(
                "sample at t = {} s: receiver state {}, but the receiver is {}",
                sample.time_s,
                if sample.receiver.is_some() {
                    "given"
                } else {
                    "missing"
                },
                if run.receiver_is_body {
                    "a body"
                } else {
                    "fixed"
                },
            )));
        }
        if run.sample_count > 0 {
            let changed = sample
                .mounts
                .iter()
                .zip(&run.snubber_named)
                .position(|(m, &named)| m.snubber_force_n.is_some() != named);
            if let Some(i) = changed {
                return Err(self.error(format!(
                    "sample at t = {} s: mount {} {} a snubber force, unlike the first sample",
                    sample.time_s,
                    run.mount_names[i],
                    if run.snubber_named[i] { "lacks" } else { "has" }
                )));
            }
        }
        let nodes = sample.node_displacements_m.len();
        if nodes != 0 && nodes != run.transmitted_paths.len() {
            return Err(self.error(format!(
                "sample at t = {} s: node displacements of {nodes} mounts, expected {} or none",
                sample.time_s,
                run.transmitted_paths.len()
            )));
        }
        Ok(())
    }
}

impl Recorder for RerunRecorder {
    fn start(&mut self, info: &RunInfo) -> Result<()> {
        if self.run.is_some() {
            return Err(self.error("the recording is already started"));
        }
        let stream = self.stream()?;
        self.log_start(stream, info)?;
        self.run = Some(RunState {
            transmitted_paths: transmitted_paths(info),
            force_paths: force_paths(info),
            snubber_paths: mount_paths(info, "snubber_force"),
            snubber_named: vec![false; info.mount_names.len()],
            rotor_names: info.rotor_names.clone(),
            mount_names: info.mount_names.clone(),
            nodes_origin_m: None,
            rotor_count: info.rotor_names.len(),
            receiver_is_body: info.receiver_is_body,
            engine_origin_m: None,
            receiver_origin_m: None,
            sample_count: 0,
            series: SeriesBuffer::new(info.mount_names.len()),
        });
        Ok(())
    }

    fn record(&mut self, sample: &Sample<'_>) -> Result<()> {
        self.stream()?;
        let Some(mut run) = self.run.take() else {
            return Err(self.error("a sample was recorded before the recording was started"));
        };
        // The state is put back whatever happens, so that a failure leaves the recorder able
        // to finish.
        let result = self.record_into(&mut run, sample);
        self.run = Some(run);
        result
    }

    fn contact(&mut self, event: &ContactEvent) -> Result<()> {
        let stream = self.stream()?;
        let Some(run) = self.run.as_ref() else {
            return Err(self.error("a contact was recorded before the recording was started"));
        };
        let Some(mount) = run.mount_names.get(event.mount) else {
            return Err(self.error(format!(
                "contact event of mount {}, but the run has {} mounts",
                event.mount,
                run.mount_names.len()
            )));
        };
        let mut text = format!(
            "{} stop {}: penetration rate {:.4e} m/s",
            event.side.name(),
            event.phase.name(),
            event.penetration_rate_m_s
        );
        if let (Some(f), Some(d)) = (event.peak_force_n, event.duration_s) {
            text.push_str(&format!(", peak force {f:.4e} N, closed {d:.4e} s"));
        }
        let level = match event.phase {
            ContactPhase::Engage => TextLogLevel::WARN,
            ContactPhase::Release => TextLogLevel::INFO,
        };
        stream.set_duration_secs(SIM_TIME, event.time_s);
        stream
            .log(
                EntityPath::from(vec![
                    EntityPathPart::new("mounts"),
                    EntityPathPart::new(mount.as_str()),
                    EntityPathPart::new("contacts"),
                ]),
                &TextLog::new(text).with_level(level),
            )
            .map_err(|e| self.error(e))
    }

    fn finish(&mut self, outcome: &RunOutcome) -> Result<()> {
        // Taken out now so that any later call is a no-op, even if this one fails.
        let Some(stream) = self.stream.take() else {
            return Ok(());
        };
        let mut result = match self.run.take() {
            Some(mut run) => {
                let result = self.flush_series(&stream, &mut run);
                self.run = Some(run);
                result
            }
            None => Ok(()),
        };
        result = result.and_then(|()| {
            stream
                .log_static(
                    "run",
                    &TextDocument::new(outcome_markdown(outcome))
                        .with_media_type(MediaType::markdown()),
                )
                .map_err(|e| self.error(e))
        });
        // Whatever failed above, what was logged is flushed and the sink closed, which writes
        // the .rrd footer. Both waits are bounded: a viewer cannot hold the run.
        let flushed = stream.flush_with_timeout(VIEWER_FLUSH_TIMEOUT);
        let closed = close_within(stream, VIEWER_FLUSH_TIMEOUT);
        match &self.file {
            Some(file) => {
                // The file's own error, if it has one, says what the OS said.
                let written = match (file.finish(), flushed) {
                    (Err(e), _) => Err(self.error(e)),
                    (Ok(()), Err(e)) => Err(self.error(e)),
                    (Ok(()), Ok(())) => Ok(()),
                };
                let result = result.and(written);
                self.complete = result.is_ok();
                result
            }
            None => {
                // A viewer that went away loses what was sent after; the run and the other
                // outputs are not at fault, so this is a warning.
                if let Err(e) = flushed {
                    self.warnings.push(format!(
                        "{}: the viewer did not take everything ({e}); what was logged after it went away is lost",
                        self.target.display()
                    ));
                }
                if !closed {
                    self.warnings.push(format!(
                        "{}: the connection did not close within {} s; left to close at exit",
                        self.target.display(),
                        VIEWER_FLUSH_TIMEOUT.as_secs()
                    ));
                }
                self.complete = result.is_ok() && self.warnings.is_empty();
                result
            }
        }
    }
}

impl RerunRecorder {
    /// Buffers `sample`, sends the series when the buffer is full and logs the 3D view at the
    /// decimated rate.
    fn record_into(&self, run: &mut RunState, sample: &Sample<'_>) -> Result<()> {
        let stream = self.stream()?;
        self.check_sample(run, sample)?;
        if run.engine_origin_m.is_none() {
            run.engine_origin_m = Some(sample.engine.position_m);
        }
        if run.receiver_origin_m.is_none() {
            run.receiver_origin_m = sample.receiver.map(|r| r.position_m);
        }
        if run.nodes_origin_m.is_none() && !sample.node_displacements_m.is_empty() {
            run.nodes_origin_m = Some(sample.node_displacements_m.to_vec());
        }
        if run.sample_count == 0 {
            for (i, mount) in sample.mounts.iter().enumerate() {
                if mount.snubber_force_n.is_some() {
                    run.snubber_named[i] = true;
                    self.log_series_style(
                        stream,
                        run.snubber_paths[i].clone(),
                        &format!("{} snubber force [N]", run.mount_names[i]),
                    )?;
                }
            }
        }
        run.series.push(sample);
        let index = run.sample_count;
        run.sample_count += 1;
        if run.series.len() >= FLUSH_ROWS {
            self.flush_series(stream, run)?;
            // A file that cannot be written stops the run now rather than at its end.
            if let Some(e) = self.file.as_ref().and_then(RrdFileHandle::error) {
                return Err(self.error(e));
            }
        }
        if index.is_multiple_of(POSE_DECIMATION) {
            self.log_view(stream, run, sample)?;
        }
        Ok(())
    }
}

impl std::fmt::Debug for RerunRecorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RerunRecorder")
            .field("target", &self.target)
            .field("options", &self.options)
            .field("finished", &self.stream.is_none())
            .field("samples", &self.run.as_ref().map(|r| r.sample_count))
            .finish_non_exhaustive()
    }
}

/// The address a viewer listens on by default.
const DEFAULT_VIEWER_ADDRESS: &str = "127.0.0.1:9876";

/// `host:port` of a `rerun+http://host:port/proxy` URL (port 9876 if none).
fn host_port(url: &str) -> String {
    let rest = url.split_once("://").map_or(url, |(_, r)| r);
    let authority = rest.split('/').next().unwrap_or(rest);
    if authority
        .rsplit_once(':')
        .is_some_and(|(_, p)| p.parse::<u16>().is_ok())
    {
        authority.to_string()
    } else {
        format!("{authority}:9876")
    }
}

/// Waits until something accepts TCP connections at `address`, for at most `timeout`.
fn wait_for_listener(address: &str, timeout: Duration) -> std::result::Result<(), String> {
    use std::net::{TcpStream, ToSocketAddrs};
    let start = std::time::Instant::now();
    let addrs: Vec<_> = address
        .to_socket_addrs()
        .map_err(|e| format!("{address} is not an address ({e})"))?
        .collect();
    loop {
        let mut last = None;
        for a in &addrs {
            // Each attempt ends by the deadline, so the whole wait stays within `timeout`.
            let left = timeout.saturating_sub(start.elapsed());
            let attempt = left
                .min(Duration::from_millis(500))
                .max(Duration::from_millis(10));
            match TcpStream::connect_timeout(a, attempt) {
                Ok(_) => return Ok(()),
                Err(e) => last = Some(e),
            }
        }
        if start.elapsed() + Duration::from_millis(100) >= timeout {
            return Err(match last {
                Some(e) => format!(
                    "no viewer is listening at {address} (tried for {} s: {e})",
                    timeout.as_secs()
                ),
                None => format!("{address} resolves to no address"),
            });
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// Closes `stream` (which drops its sink: for a viewer, Rerun's client waits for it without
/// a bound) on another thread, waiting at most `timeout`; whether it closed.
fn close_within(stream: RecordingStream, timeout: Duration) -> bool {
    let (done_tx, done_rx) = std::sync::mpsc::channel();
    let spawned = std::thread::Builder::new()
        .name("rerun-close".into())
        .spawn(move || {
            stream.disconnect();
            drop(stream);
            // The receiver may have given up waiting; nothing to do then.
            let _ = done_tx.send(());
        });
    match spawned {
        Ok(_) => done_rx.recv_timeout(timeout).is_ok(),
        Err(_) => false,
    }
}

/// The stream builder shared by the constructors.
fn builder() -> RecordingStreamBuilder {
    // Enabled whatever the RERUN environment variable says: the user asked for this output.
    RecordingStreamBuilder::new(APPLICATION_ID).enabled(true)
}

/// A Rerun failure on `target`.
fn write_error(target: &Path, reason: impl std::fmt::Display) -> Error {
    Error::Write {
        path: target.to_path_buf(),
        reason: reason.to_string(),
    }
}

/// `transmitted/<mount>` for each mount; the name is one path part, whatever it contains.
fn mount_paths(info: &RunInfo, leaf: &str) -> Vec<EntityPath> {
    info.mount_names
        .iter()
        .map(|name| {
            EntityPath::from(vec![
                EntityPathPart::new("mounts"),
                EntityPathPart::new(name.as_str()),
                EntityPathPart::new(leaf),
            ])
        })
        .collect()
}

/// `mounts/<mount>/transmitted`, in the scene's order.
fn transmitted_paths(info: &RunInfo) -> Vec<EntityPath> {
    mount_paths(info, "transmitted")
}

/// `mounts/<mount>/bottom_force`, in the scene's order.
fn force_paths(info: &RunInfo) -> Vec<EntityPath> {
    mount_paths(info, "bottom_force")
}

/// The layout every recording opens with (module documentation).
pub fn blueprint(info: &RunInfo) -> rerun::blueprint::Blueprint {
    use rerun::blueprint::components::PanelState;
    use rerun::blueprint::{
        Blueprint, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel, Spatial3DView,
        TextDocumentView, TimePanel, TimeSeriesView, Vertical,
    };
    let transmitted: Vec<String> = transmitted_paths(info)
        .iter()
        .map(|p| p.to_string())
        .collect();
    let mut plots: Vec<ContainerLike> = vec![
        TimeSeriesView::new("transmitted acceleration [m/s^2]")
            .with_origin("/")
            .with_contents(transmitted)
            .into(),
        TimeSeriesView::new("engine acceleration [m/s^2]")
            .with_origin("/engine/acceleration")
            .into(),
        TimeSeriesView::new("crank speed [rpm]")
            .with_origin("/crank/rpm")
            .into(),
        TimeSeriesView::new("crank angle [deg]")
            .with_origin("/crank/angle_deg")
            .into(),
    ];
    let mut shares = vec![3.0, 2.0, 1.0, 1.0];
    // The stops' forces, when a mount has one: the contacts are what such a run is for.
    let snubbers: Vec<String> = mount_paths(info, "snubber_force")
        .iter()
        .zip(&info.mount_snubbers)
        .filter(|(_, &has)| has)
        .map(|(p, _)| p.to_string())
        .collect();
    if !snubbers.is_empty() {
        plots.push(
            TimeSeriesView::new("snubber force [N]")
                .with_origin("/")
                .with_contents(snubbers)
                .into(),
        );
        shares.push(2.0);
    }
    plots.push(TextDocumentView::new("run").with_origin("/run").into());
    shares.push(1.5);
    Blueprint::new(
        Horizontal::new([
            Spatial3DView::new("engine on its mounts")
                .with_origin("/world")
                .into(),
            Vertical::new(plots).with_row_shares(shares).into(),
        ])
        .with_column_shares([3.0, 2.0]),
    )
    .with_auto_views(false)
    // The views get the room: the side panels fold away, the timeline stays.
    .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
    .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
    .with_time_panel(
        TimePanel::new()
            .with_state(PanelState::Collapsed)
            .with_timeline(SIM_TIME),
    )
}

/// A material's colour in the 3D view.
fn material_color(name: &str) -> [u8; 3] {
    match name {
        "aluminium" => [190, 195, 205],
        "steel" => [90, 95, 110],
        "rubber" => [20, 20, 20],
        _ => [150, 90, 200],
    }
}

fn f32s(v: [f64; 3]) -> [f32; 3] {
    v.map(|c| c as f32)
}

/// A body's displayed pose as a map of body-frame points to world points.
struct DisplayedPose {
    translation_m: [f64; 3],
    rotation_xyzw: [f64; 4],
}

impl DisplayedPose {
    fn apply(&self, local_m: [f64; 3]) -> [f64; 3] {
        let r = rotate(self.rotation_xyzw, local_m);
        std::array::from_fn(|i| self.translation_m[i] + r[i])
    }
}

fn displayed(body: &BodySample, origin_m: [f64; 3], gain: f64) -> DisplayedPose {
    DisplayedPose {
        translation_m: std::array::from_fn(|i| {
            origin_m[i] + gain * (body.position_m[i] - origin_m[i])
        }),
        rotation_xyzw: unit_quaternion(body.orientation_xyzw),
    }
}

/// The body's displayed pose: its displacement from `origin_m` multiplied by `gain`, and its
/// orientation.
fn pose(body: &BodySample, origin_m: [f64; 3], gain: f64) -> Transform3D {
    let translation_m: [f64; 3] =
        std::array::from_fn(|i| origin_m[i] + gain * (body.position_m[i] - origin_m[i]));
    let [x, y, z, w] = unit_quaternion(body.orientation_xyzw);
    Transform3D::from_translation_rotation(
        translation_m,
        Quaternion::from_xyzw([x as f32, y as f32, z as f32, w as f32]),
    )
}

/// `q` normalised; the identity for a zero or non-finite `q` (such as a default sample's).
fn unit_quaternion(q: [f64; 4]) -> [f64; 4] {
    let norm = q.iter().map(|c| c * c).sum::<f64>().sqrt();
    if norm.is_finite() && norm > 1e-12 {
        q.map(|c| c / norm)
    } else {
        [0.0, 0.0, 0.0, 1.0]
    }
}

/// The inverse of the unit quaternion `[x, y, z, w]`.
fn conjugate([x, y, z, w]: [f64; 4]) -> [f64; 4] {
    [-x, -y, -z, w]
}

/// `v` rotated by the unit quaternion `q` = `[u, w]`: `v + 2 w (u x v) + 2 u x (u x v)`.
fn rotate(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let u = [q[0], q[1], q[2]];
    let w = q[3];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let uv = cross(u, v);
    let uuv = cross(u, uv);
    std::array::from_fn(|i| v[i] + 2.0 * (w * uv[i] + uuv[i]))
}

/// The `mountsim` document: version, scene, rates and chains.
fn metadata_markdown(info: &RunInfo, options: &RerunOptions) -> String {
    let scales = match &options.geometry {
        Some(g) => format!(
            "- 3D view: displacements x{} (the time series are true); force arrows {} N per m\n",
            options.display_gain, g.force_n_per_m
        ),
        None => String::new(),
    };
    let mut text = format!(
        "# mountsim {}\n\n\
         - scene: `{}`\n\
         - recording rate: {} Hz\n\
         - duration: {} s\n\
         - receiver: {}\n\
         - rotors: {}\n",
        info.version,
        info.scene_path,
        info.record_rate_hz,
        info.duration_s,
        if info.receiver_is_body {
            "body"
        } else {
            "fixed"
        },
        info.rotor_names.join(", "),
    );
    text.push_str(&scales);
    for chain in &info.chains {
        text.push_str(&format!(
            "\n## mount `{}`\n\n\
             - element counts: {}\n\
             - node masses: {:?} kg\n\
             - stiffnesses: {:?} N/m\n\
             - dashpots: {:?} N s/m\n",
            chain.mount,
            chain.element_counts.join(", "),
            chain.node_masses_kg,
            chain.stiffness_n_m,
            chain.dashpots_n_s_m,
        ));
    }
    text
}

/// The `run` document.
fn outcome_markdown(outcome: &RunOutcome) -> String {
    match outcome {
        RunOutcome::Completed { summary } => {
            let json = serde_json::to_string_pretty(summary)
                .unwrap_or_else(|e| format!("(the summary cannot be shown: {e})"));
            format!("# run: completed\n\n## summary\n\n```json\n{json}\n```\n")
        }
        RunOutcome::Failed { time_s, message } => {
            format!("# run: failed\n\nat t = {time_s} s:\n\n```text\n{message}\n```\n")
        }
        RunOutcome::Interrupted { time_s } => {
            format!("# run: interrupted\n\nat t = {time_s} s\n")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotate_by_conjugate_undoes_rotate() {
        let h = std::f64::consts::FRAC_1_SQRT_2;
        // 90 degrees about z.
        let q = [0.0, 0.0, h, h];
        let v = rotate(q, [1.0, 0.0, 0.0]);
        assert!((v[0]).abs() < 1e-12 && (v[1] - 1.0).abs() < 1e-12 && v[2].abs() < 1e-12);
        let back = rotate(conjugate(q), v);
        assert!((back[0] - 1.0).abs() < 1e-12 && back[1].abs() < 1e-12);
    }

    #[test]
    fn zero_quaternion_is_identity() {
        assert_eq!(unit_quaternion([0.0; 4]), [0.0, 0.0, 0.0, 1.0]);
        assert_eq!(unit_quaternion([0.0, 0.0, 0.0, 2.0]), [0.0, 0.0, 0.0, 1.0]);
    }
}
