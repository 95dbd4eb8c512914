//! The fault catalogue: bad *conditions*, provoked for real, each with its expected outcome.
//!
//! - **Write failures** on every kind of output: a full disk (a small tmpfs, where the
//!   machine allows `mount -t tmpfs`), a file-size limit that fails every write after N bytes
//!   (`ulimit -f`, `EFBIG`), an `EIO` writer under the MCAP recorder, a read-only folder, a
//!   target that is a folder, one file named by two outputs, and standard output on
//!   `/dev/full`. The target is never replaced by an incomplete file, "wrote" is never
//!   printed for it, the message names the file and the OS error once, the exit code is 1,
//!   nothing is left behind, and a file that was there stays byte-identical.
//! - **Viewers**: `connect` to nothing and `spawn` with no viewer fail within seconds with a
//!   clear message. (A viewer killed during a streamed run is `tests/faults/viewer.sh`, which
//!   needs the Rerun viewer from the Python venv of the test command.)
//! - **Signals**: SIGTERM and SIGINT during `run` leave a complete recording marked as
//!   interrupted (exit 143 and 130), a Parquet table marked likewise, and no CSV or WAV (they
//!   have no place to say so); a second SIGINT stops at once and leaves no incomplete
//!   file; a signal during `compare` or `design` leaves no output at all.
//! - **Long runs**: resident memory stays flat (a 30 s run here; 600 s with `--ignored`), and
//!   the message counts match the duration.
//! - **Concurrency**: two runs writing one target with `--force` leave one of the two
//!   complete files; two shards run at once merge into the sequential result.
//! - **Resource bounds**: a run whose output or computing time would be absurd is refused
//!   before it starts, with the estimate.

mod common;

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use common::{bin, entries, mountsim, stderr, McapFile};

const SCENE: &str = "scenes/standard-periodic-3000rpm.json";
const MOUNT: &str = "scenes/mounts/fig10-material.json";
const SPEC: &str = "tests/design/small-spec.json";

/// A tmpfs mounted on a fresh temporary folder, unmounted when dropped.
struct Tmpfs {
    dir: tempfile::TempDir,
}

impl Tmpfs {
    /// Mounts a tmpfs of `options` (such as `size=1m` or `ro`), or says why it cannot.
    fn mount(options: &str) -> Result<Tmpfs, String> {
        let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
        let o = Command::new("mount")
            .args(["-t", "tmpfs", "-o", options, "tmpfs"])
            .arg(dir.path())
            .output()
            .map_err(|e| format!("cannot run mount: {e}"))?;
        if !o.status.success() {
            return Err(format!(
                "mount -t tmpfs is not allowed here: {}",
                String::from_utf8_lossy(&o.stderr).trim()
            ));
        }
        Ok(Tmpfs { dir })
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }

    /// Fills the file system to the last byte.
    fn fill(&self) {
        let mut f = std::fs::File::create(self.path().join("filler")).expect("filler");
        let block = vec![0u8; 64 * 1024];
        loop {
            if f.write_all(&block).is_err() {
                break;
            }
        }
        let small = [0u8; 1];
        while f.write_all(&small).is_ok() {}
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(self.dir.path()).status();
    }
}

/// Mounts a tmpfs or prints why the test is skipped.
macro_rules! tmpfs_or_skip {
    ($options:expr) => {
        match Tmpfs::mount($options) {
            Ok(t) => t,
            Err(reason) => {
                eprintln!("SKIP: {reason}");
                return;
            }
        }
    };
}

/// Checks the outcome of a failed write: exit 1, the target and the OS error named once,
/// no "wrote" for it, and the folder holding exactly `left`.
fn assert_write_failed(
    o: &std::process::Output,
    target: &Path,
    os_error: &str,
    dir: &Path,
    left: &[&str],
) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "exit code; stderr: {err}");
    let name = target.display().to_string();
    assert!(
        err.contains(&format!("{name}: cannot write: ")),
        "names the target: {err}"
    );
    assert_eq!(err.matches(os_error).count(), 1, "the OS error once: {err}");
    assert!(!err.contains(&format!("wrote {name}")), "no 'wrote': {err}");
    assert!(!err.contains("panicked"), "{err}");
    let mut expected: Vec<String> = left.iter().map(|s| s.to_string()).collect();
    expected.sort();
    assert_eq!(entries(dir), expected, "what is left in {}", dir.display());
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

#[test]
fn a_full_disk_keeps_nothing_and_leaves_an_existing_recording_as_it_was() {
    let fs = tmpfs_or_skip!("size=1m");
    let dir = fs.path();
    // A good short recording first, then a run too large for the disk over it.
    let target = dir.join("y.mcap");
    let o = mountsim(&[
        "run",
        SCENE,
        "--duration",
        "0.01",
        "--mcap",
        &s(&target),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let good = std::fs::read(&target).expect("the good file");
    McapFile::read(&target).expect("valid");

    // A new file that does not fit: nothing is left.
    let other = dir.join("z.mcap");
    let o = mountsim(&["run", SCENE, "--duration", "0.5", "--mcap", &s(&other)]);
    assert_write_failed(
        &o,
        &other,
        "No space left on device (os error 28)",
        dir,
        &["y.mcap"],
    );
    assert!(stderr(&o).contains("no file was left"), "{}", stderr(&o));
    // The same over the good file with --force: it stays as it was.
    let o = mountsim(&[
        "run",
        SCENE,
        "--duration",
        "0.5",
        "--mcap",
        &s(&target),
        "--force",
    ]);
    assert_write_failed(
        &o,
        &target,
        "No space left on device (os error 28)",
        dir,
        &["y.mcap"],
    );
    assert!(
        stderr(&o).contains("the existing file is unchanged"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        std::fs::read(&target).expect("still there"),
        good,
        "byte-identical"
    );

    // The .rrd of a run with its chain nodes does not fit either.
    let rrd = dir.join("y.rrd");
    let o = mountsim(&[
        "run",
        SCENE,
        "--duration",
        "1",
        "--nodes",
        "--rerun",
        &format!("save={}", s(&rrd)),
    ]);
    assert_write_failed(
        &o,
        &rrd,
        "No space left on device (os error 28)",
        dir,
        &["y.mcap"],
    );
}

#[test]
fn a_full_disk_fails_plots_and_json_files_cleanly() {
    let fs = tmpfs_or_skip!("size=256k");
    fs.fill();
    let dir = fs.path();
    let filler = ["filler"];
    for ext in ["png", "svg"] {
        let plot = dir.join(format!("bands.{ext}"));
        let o = mountsim(&["bands", MOUNT, "--plot", &s(&plot)]);
        assert_write_failed(
            &o,
            &plot,
            "No space left on device (os error 28)",
            dir,
            &filler,
        );
    }
    let out = dir.join("designed.json");
    let o = mountsim(&["design", SPEC, "--out", &s(&out), "--quiet"]);
    assert_write_failed(
        &o,
        &out,
        "No space left on device (os error 28)",
        dir,
        &filler,
    );
}

/// Runs the binary with every file limited to `kib` KiB: a write beyond fails with EFBIG
/// ("File too large"), deterministically after that many bytes.
fn limited(kib: u32, args: &[&str]) -> std::process::Output {
    Command::new("bash")
        .arg("-c")
        .arg(format!("trap '' XFSZ; ulimit -f {kib}; exec \"$@\""))
        .arg("limited")
        .arg(env!("CARGO_BIN_EXE_mountsim"))
        .args(args)
        .current_dir(common::root())
        .output()
        .expect("bash runs")
}

#[test]
fn a_write_that_fails_after_n_bytes_keeps_nothing_for_every_output() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let efbig = "File too large (os error 27)";
    let mcap = d.join("run.mcap");
    let o = limited(
        64,
        &["run", SCENE, "--duration", "0.2", "--mcap", &s(&mcap)],
    );
    assert_write_failed(&o, &mcap, efbig, d, &[]);

    let rrd = d.join("run.rrd");
    let o = limited(
        64,
        &[
            "run",
            SCENE,
            "--duration",
            "0.5",
            "--nodes",
            "--rerun",
            &format!("save={}", s(&rrd)),
        ],
    );
    assert_write_failed(&o, &rrd, efbig, d, &[]);

    for ext in ["png", "svg"] {
        let plot = d.join(format!("frf.{ext}"));
        let o = limited(4, &["frf", MOUNT, "--plot", &s(&plot)]);
        assert_write_failed(&o, &plot, efbig, d, &[]);
    }

    let candidates = d.join("candidates.json");
    let o = limited(
        1,
        &[
            "design",
            SPEC,
            "--shard",
            "1/1",
            "--candidates-out",
            &s(&candidates),
            "--quiet",
        ],
    );
    assert_write_failed(&o, &candidates, efbig, d, &[]);

    // merge: its inputs written without a limit, its output with one.
    let part = d.join("part.json");
    let o = mountsim(&[
        "design",
        SPEC,
        "--shard",
        "1/1",
        "--candidates-out",
        &s(&part),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let merged = d.join("merged.json");
    let o = limited(1, &["merge", &s(&part), "--out", &s(&merged)]);
    assert_write_failed(&o, &merged, efbig, d, &["part.json"]);
}

#[test]
fn standard_output_on_a_full_device_is_an_error_not_a_panic() {
    for args in [
        vec!["bands", MOUNT, "--csv"],
        vec!["bands", MOUNT, "--json"],
        vec!["frf", MOUNT, "--csv"],
    ] {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .expect("/dev/full");
        let o = bin()
            .args(&args)
            .stdout(Stdio::from(full))
            .output()
            .expect("runs");
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert_eq!(
            err.trim(),
            "error: cannot write to standard output: No space left on device (os error 28)",
            "{args:?}"
        );
    }
}

#[test]
fn a_read_only_folder_is_refused_before_any_work() {
    let fs = tmpfs_or_skip!("ro,size=64k");
    let dir = fs.path();
    let mcap = dir.join("x.mcap");
    let start = Instant::now();
    let o = mountsim(&["run", SCENE, "--duration", "100", "--mcap", &s(&mcap)]);
    assert_write_failed(&o, &mcap, "Read-only file system (os error 30)", dir, &[]);
    assert!(
        start.elapsed() < Duration::from_secs(5),
        "refused before the run"
    );
    let plot = dir.join("b.png");
    let o = mountsim(&["bands", MOUNT, "--plot", &s(&plot)]);
    assert_write_failed(&o, &plot, "Read-only file system (os error 30)", dir, &[]);
    let out = dir.join("d.json");
    let o = mountsim(&["design", SPEC, "--out", &s(&out), "--quiet"]);
    assert_write_failed(&o, &out, "Read-only file system (os error 30)", dir, &[]);
}

#[test]
fn a_folder_as_target_and_one_file_for_two_outputs_are_refused() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    std::fs::create_dir(d.join("sub")).expect("sub");
    let o = mountsim(&[
        "run",
        SCENE,
        "--duration",
        "0.01",
        "--mcap",
        &s(&d.join("sub")),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stderr(&o).trim(),
        format!("error: {}: cannot write: it is a folder", s(&d.join("sub")))
    );
    let same = d.join("same.rec");
    let other_spelling = d.join("sub/../same.rec");
    let o = mountsim(&[
        "run",
        SCENE,
        "--duration",
        "0.01",
        "--mcap",
        &s(&same),
        "--rerun",
        &format!("save={}", s(&other_spelling)),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("is also the file of --mcap; give each output its own file"),
        "{}",
        stderr(&o)
    );
    assert_eq!(entries(d), vec!["sub".to_string()]);
}

/// A writer that takes `limit` bytes and then fails every write with EIO.
struct FailingWriter {
    inner: std::io::Cursor<Vec<u8>>,
    limit: u64,
}

impl std::io::Write for FailingWriter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let room = self.limit.saturating_sub(self.inner.position());
        if room == 0 {
            return Err(std::io::Error::from_raw_os_error(5));
        }
        let n = buf.len().min(room as usize);
        self.inner.write(&buf[..n])
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl std::io::Seek for FailingWriter {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        self.inner.seek(pos)
    }
}

#[test]
fn an_eio_writer_under_the_mcap_recorder_is_reported_once_and_never_complete() {
    use mountsim::record::mcap::{McapOptions, McapRecorder};
    use mountsim::record::{BodySample, MountSample, Recorder, RunInfo, RunOutcome, Sample};
    for limit in [0u64, 100, 5_000, 200_000] {
        let name = PathBuf::from("eio.mcap");
        let sink = FailingWriter {
            inner: std::io::Cursor::new(Vec::new()),
            limit,
        };
        let created = McapRecorder::to_writer(Box::new(sink), &name, McapOptions::default());
        let mut recorder = match created {
            Ok(r) => r,
            Err(e) => {
                // The magic bytes did not fit.
                assert_eq!(
                    e.to_string(),
                    "eio.mcap: cannot write: Input/output error (os error 5)"
                );
                continue;
            }
        };
        let info = RunInfo {
            scene_path: "s.json".into(),
            scene_text: "{}".into(),
            mount_names: vec!["m".into()],
            rotor_names: vec![],
            receiver_is_body: false,
            mount_snubbers: vec![false],
            chains: vec![],
            record_rate_hz: 1000.0,
            duration_s: 10.0,
            version: "test".into(),
        };
        let mut error = recorder.start(&info).err();
        let mounts = [MountSample {
            transmitted_acceleration_m_s2: 1.0,
            bottom_force_n: 2.0,
            snubber_force_n: None,
        }];
        for i in 0..10_000 {
            if error.is_some() {
                break;
            }
            let sample = Sample {
                time_s: i as f64 * 1e-3,
                crank_angle_rad: 0.0,
                rpm: 3000.0,
                engine: BodySample {
                    orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
                    ..Default::default()
                },
                receiver: None,
                mounts: &mounts,
                rotor_forces_n: &[],
                node_displacements_m: &[],
            };
            error = recorder.record(&sample).err();
        }
        let finished = recorder.finish(&RunOutcome::Failed {
            time_s: 0.0,
            message: "stopped".into(),
        });
        let e = error
            .or(finished.err())
            .expect("a failure within the limit");
        assert_eq!(
            e.to_string(),
            "eio.mcap: cannot write: Input/output error (os error 5)",
            "limit {limit}"
        );
        assert!(!recorder.is_complete(), "limit {limit}");
    }
}

/// Waits for `child` at most `timeout`; kills it and fails the test if it is still running.
fn wait_for(child: &mut Child, timeout: Duration) -> ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("try_wait") {
            return status;
        }
        if start.elapsed() > timeout {
            let _ = child.kill();
            panic!("still running after {timeout:?}: a hang");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn output_of(mut child: Child, timeout: Duration) -> (ExitStatus, String) {
    let status = wait_for(&mut child, timeout);
    let mut err = String::new();
    if let Some(mut e) = child.stderr.take() {
        use std::io::Read as _;
        e.read_to_string(&mut err).expect("stderr");
    }
    (status, err)
}

fn free_port() -> u16 {
    let l = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    l.local_addr().expect("addr").port()
}

#[test]
fn connecting_to_no_viewer_fails_within_seconds() {
    let port = free_port();
    let start = Instant::now();
    let child = bin()
        .args(["run", SCENE, "--duration", "0.5"])
        .arg("--rerun")
        .arg(format!("connect=127.0.0.1:{port}"))
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .expect("spawn");
    let (status, err) = output_of(child, Duration::from_secs(20));
    assert_eq!(status.code(), Some(1), "{err}");
    assert!(
        start.elapsed() < Duration::from_secs(8),
        "{:?}",
        start.elapsed()
    );
    assert!(
        err.contains(&format!("no viewer is listening at 127.0.0.1:{port}")),
        "{err}"
    );
    assert!(err.contains("--rerun save=FILE.rrd"), "{err}");
}

#[test]
fn spawning_without_a_viewer_binary_fails_within_seconds() {
    if std::net::TcpStream::connect("127.0.0.1:9876").is_ok() {
        eprintln!("SKIP: a viewer is listening on the default port; spawn would use it");
        return;
    }
    let empty = tempfile::tempdir().expect("temp dir");
    let start = Instant::now();
    let child = bin()
        .args(["run", SCENE, "--duration", "0.5", "--rerun", "spawn"])
        .env("PATH", empty.path())
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .expect("spawn");
    let (status, err) = output_of(child, Duration::from_secs(20));
    assert_eq!(status.code(), Some(1), "{err}");
    assert!(
        start.elapsed() < Duration::from_secs(8),
        "{:?}",
        start.elapsed()
    );
    assert!(
        err.starts_with("error: <rerun spawn>: cannot write: "),
        "{err}"
    );
    assert!(err.to_lowercase().contains("path"), "{err}");
}

fn kill(child: &Child, signal: &str) {
    let ok = Command::new("kill")
        .arg(format!("-{signal}"))
        .arg(child.id().to_string())
        .status()
        .expect("kill runs")
        .success();
    assert!(ok, "kill -{signal}");
}

/// Waits until a temporary file in `dir` holds at least `bytes`.
fn wait_for_partial(dir: &Path, bytes: u64, child: &mut Child) {
    let start = Instant::now();
    loop {
        let grown = std::fs::read_dir(dir).expect("dir").any(|e| {
            let e = e.expect("entry");
            e.file_name().to_string_lossy().contains(".partial-")
                && e.metadata().map(|m| m.len() >= bytes).unwrap_or(false)
        });
        if grown {
            return;
        }
        if let Some(status) = child.try_wait().expect("try_wait") {
            panic!("ended before the signal: {status}");
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no partial file grew"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn sigterm_and_sigint_during_a_run_keep_a_complete_recording_marked_interrupted() {
    for (signal, code) in [("TERM", 143), ("INT", 130)] {
        let dir = tempfile::tempdir().expect("temp dir");
        let mcap = dir.path().join("x.mcap");
        let mut child = bin()
            .args(["run", SCENE, "--duration", "60", "--mcap", &s(&mcap)])
            .stderr(Stdio::piped())
            .stdout(Stdio::null())
            .spawn()
            .expect("spawn");
        wait_for_partial(dir.path(), 200_000, &mut child);
        kill(&child, signal);
        let (status, err) = output_of(child, Duration::from_secs(30));
        assert_eq!(status.code(), Some(code), "SIG{signal}: {err}");
        assert!(err.contains("(interrupted at t = "), "{err}");
        assert_eq!(entries(dir.path()), vec!["x.mcap".to_string()], "{err}");
        let file = McapFile::read(&mcap).expect("a valid file");
        assert_eq!(file.status(), "interrupted");
        // Every sample on every channel; the Foxglove 3D channels at every 10th.
        let samples = file.counts["/engine/state"];
        assert!(samples > 100, "{:?}", file.counts);
        for (topic, &count) in &file.counts {
            assert_eq!(
                count,
                expected_count(topic, samples),
                "{topic}: {:?}",
                file.counts
            );
        }
    }
}

/// The Parquet file's key-value metadata and its `time_s` column, read with the parquet
/// crate's Arrow reader.
#[cfg(feature = "parquet")]
fn read_parquet(path: &Path) -> (std::collections::BTreeMap<String, String>, Vec<f64>) {
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    let file = std::fs::File::open(path).expect("parquet file");
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).expect("a valid Parquet file");
    let meta = builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .map(|kv| {
            kv.iter()
                .map(|e| (e.key.clone(), e.value.clone().unwrap_or_default()))
                .collect()
        })
        .unwrap_or_default();
    let mut time_s = Vec::new();
    for batch in builder.build().expect("reader") {
        let batch = batch.expect("a record batch");
        let column = batch
            .column_by_name("time_s")
            .expect("a time_s column")
            .as_any()
            .downcast_ref::<arrow_array::Float64Array>()
            .expect("doubles")
            .clone();
        time_s.extend(column.values().iter().copied());
    }
    (meta, time_s)
}

/// The tables and the sound under a signal, as the recordings are: the Parquet file is kept,
/// complete and marked interrupted (its metadata says when), with every sample the MCAP of
/// the same run holds; a CSV has no place to say so and a WAV is written only at the end,
/// so neither is left, and no temporary file either.
#[cfg(feature = "parquet")]
#[test]
fn a_signal_during_a_run_keeps_the_parquet_marked_and_leaves_no_csv_or_wav() {
    for (signal, code) in [("INT", 130), ("TERM", 143)] {
        let dir = tempfile::tempdir().expect("temp dir");
        let p = |name: &str| s(&dir.path().join(name));
        let mut child = bin()
            .args(["run", SCENE, "--duration", "60"])
            .arg("--mcap")
            .arg(p("x.mcap"))
            .arg("--parquet")
            .arg(p("x.parquet"))
            .arg("--csv")
            .arg(p("x.csv"))
            .arg("--wav")
            .arg(p("x.wav"))
            .stderr(Stdio::piped())
            .stdout(Stdio::null())
            .spawn()
            .expect("spawn");
        wait_for_partial(dir.path(), 1_000_000, &mut child);
        kill(&child, signal);
        let (status, err) = output_of(child, Duration::from_secs(30));
        assert_eq!(status.code(), Some(code), "SIG{signal}: {err}");
        assert_eq!(entries(dir.path()), ["x.mcap", "x.parquet"], "{err}");
        for gone in ["x.csv", "x.wav"] {
            assert!(
                err.contains(&format!(
                    "{}: not written whole, so not kept; no file was left",
                    p(gone)
                )),
                "{gone}: {err}"
            );
        }
        let mcap = McapFile::read(&dir.path().join("x.mcap")).expect("a valid MCAP");
        assert_eq!(mcap.status(), "interrupted");
        let (meta, time_s) = read_parquet(&dir.path().join("x.parquet"));
        assert_eq!(meta["mountsim.status"], "interrupted", "{meta:?}");
        assert!(!meta.contains_key("mountsim.summary"), "{meta:?}");
        // The same samples as the MCAP's, from t = 0 in steps of the recording period up to
        // the time the metadata gives.
        assert_eq!(time_s.len() as u64, mcap.counts["/engine/state"]);
        assert!(time_s.len() > 1000, "{} rows", time_s.len());
        for (k, t) in time_s.iter().enumerate() {
            assert!((t - k as f64 * 1e-4).abs() < 1e-9, "row {k}: t = {t}");
        }
        let stopped: f64 = meta["mountsim.status_detail"]
            .trim_start_matches("at t = ")
            .trim_end_matches(" s")
            .parse()
            .expect("a time");
        let last = time_s.last().copied().unwrap_or(f64::NAN);
        assert!(
            (stopped - last).abs() <= 1e-4 + 1e-9,
            "stopped {stopped}, last row {last}"
        );
    }
}

#[test]
fn a_second_sigint_stops_at_once_and_leaves_no_incomplete_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mcap = dir.path().join("x.mcap");
    let mut child = bin()
        .args(["run", SCENE, "--duration", "60", "--mcap", &s(&mcap)])
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .expect("spawn");
    wait_for_partial(dir.path(), 200_000, &mut child);
    kill(&child, "INT");
    kill(&child, "INT");
    let (status, err) = output_of(child, Duration::from_secs(30));
    assert_eq!(status.code(), Some(130), "{err}");
    // Either the second signal came before the file was moved into place (nothing is
    // left) or after (the complete file is).
    match entries(dir.path()).as_slice() {
        [] => assert!(err.contains("incomplete output file(s) removed"), "{err}"),
        [one] if one == "x.mcap" => {
            McapFile::read(&mcap).expect("valid");
        }
        other => panic!("left {other:?}: {err}"),
    }
}

#[test]
fn a_signal_during_compare_or_design_leaves_no_output() {
    let cases: [(&[&str], &str, i32); 2] = [
        (
            &["compare", "scenes/compare-plain-vs-periodic.json"],
            "INT",
            130,
        ),
        (
            &["design", "scenes/design-standard.json", "--quiet"],
            "TERM",
            143,
        ),
    ];
    for (args, signal, code) in cases {
        let dir = tempfile::tempdir().expect("temp dir");
        let mut cmd = bin();
        cmd.args(args);
        let plot = dir.path().join("p.png");
        cmd.arg("--plot").arg(&plot);
        if args[0] == "design" {
            cmd.arg("--out").arg(dir.path().join("d.json"));
        }
        let mut child = cmd
            .stderr(Stdio::piped())
            .stdout(Stdio::null())
            .spawn()
            .expect("spawn");
        // The outputs' temporary files exist from the start; the work has begun.
        let start = Instant::now();
        while entries(dir.path()).is_empty() {
            assert!(
                start.elapsed() < Duration::from_secs(30),
                "no output prepared"
            );
            if let Some(status) = child.try_wait().expect("try_wait") {
                panic!("{args:?} ended before the signal: {status}");
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        std::thread::sleep(Duration::from_millis(1500));
        assert!(
            child.try_wait().expect("try_wait").is_none(),
            "{args:?} ended too soon for the test"
        );
        kill(&child, signal);
        let (status, err) = output_of(child, Duration::from_secs(10));
        assert_eq!(status.code(), Some(code), "{args:?}: {err}");
        assert!(
            entries(dir.path()).is_empty(),
            "{args:?}: {:?}",
            entries(dir.path())
        );
        assert!(err.contains("incomplete output file(s) removed"), "{err}");
    }
}

/// Resident memory of a process, bytes.
fn rss_bytes(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Runs `duration_s` of the standard scene with `--mcap`, sampling the resident memory;
/// checks that it stays flat after the start and that every channel holds one message per
/// recorded sample.
///
/// The bound: 2 MB of allocator slack, plus what the MCAP writer must keep for the file's
/// summary section, its chunk and message indexes: under 1 KB per 1 MiB chunk, so a
/// thousandth of the file. Everything else (the metrics, the chains, the buffers) is of
/// fixed size; the series the metrics kept before grew by 96 bytes per sample.
fn long_run(duration_s: f64) {
    let dir = tempfile::tempdir().expect("temp dir");
    let mcap = dir.path().join("long.mcap");
    let mut child = bin()
        .args([
            "run",
            SCENE,
            "--duration",
            &duration_s.to_string(),
            "--mcap",
            &s(&mcap),
            "--quiet",
        ])
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .expect("spawn");
    let start = Instant::now();
    let mut samples: Vec<(f64, u64)> = Vec::new();
    let status = loop {
        if let Some(status) = child.try_wait().expect("try_wait") {
            break status;
        }
        if let Some(rss) = rss_bytes(child.id()) {
            samples.push((start.elapsed().as_secs_f64(), rss));
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(status.success(), "exit {status}");
    let wall = start.elapsed().as_secs_f64();
    // From a fifth of the run on (after the set-up), the memory may not grow.
    let settled: Vec<u64> = samples
        .iter()
        .filter(|(t, _)| *t > 0.2 * wall)
        .map(|&(_, r)| r)
        .collect();
    assert!(settled.len() >= 10, "too few samples: {samples:?}");
    let first = settled[0];
    let max = *settled.iter().max().expect("samples");
    let growth = max.saturating_sub(first);
    let file_bytes = std::fs::metadata(&mcap).expect("the file").len();
    let growth_bound_bytes = 2_000_000 + file_bytes / 1000;
    eprintln!(
        "{duration_s} s simulated in {wall:.1} s: RSS {:.1} MB after set-up, at most {:.1} MB, growth {:.2} MB (bound {:.1} MB), {} RSS samples, file {:.1} MB",
        first as f64 / 1e6,
        max as f64 / 1e6,
        growth as f64 / 1e6,
        growth_bound_bytes as f64 / 1e6,
        settled.len(),
        file_bytes as f64 / 1e6
    );
    assert!(
        growth <= growth_bound_bytes,
        "memory grew by {growth} bytes"
    );
    let file = McapFile::read(&mcap).expect("valid");
    assert_eq!(file.status(), "completed");
    // 10 kHz recording: one message per channel per 0.1 ms.
    let expected = (duration_s * 10_000.0).round() as u64;
    for (topic, count) in &file.counts {
        assert_eq!(*count, expected_count(topic, expected), "{topic}");
    }
}

/// The messages a channel holds for `samples` recorded samples: all of them, but for the
/// Foxglove 3D channels, which take every `SCENE_DECIMATION`-th from the first.
fn expected_count(topic: &str, samples: u64) -> u64 {
    match topic {
        "/tf" | "/scene" => samples.div_ceil(mountsim::record::mcap::SCENE_DECIMATION),
        _ => samples,
    }
}

#[test]
fn a_long_run_keeps_its_memory_flat() {
    // 30 s simulated: 300,000 samples; the kept series would add 29 MB.
    long_run(30.0);
}

#[test]
#[ignore = "600 s simulated: about 4.7 GB of MCAP and several minutes; run with --ignored"]
fn a_600_second_run_keeps_its_memory_flat() {
    long_run(600.0);
}

#[test]
fn two_runs_forcing_one_target_leave_one_complete_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    // References, one at a time.
    let durations = ["0.3", "0.4"];
    let mut references = Vec::new();
    for (i, dur) in durations.iter().enumerate() {
        let p = d.join(format!("ref{i}.mcap"));
        let o = mountsim(&["run", SCENE, "--duration", dur, "--mcap", &s(&p), "--quiet"]);
        assert!(o.status.success(), "{}", stderr(&o));
        references.push(std::fs::read(&p).expect("reference"));
    }
    assert_ne!(references[0], references[1]);
    let target = d.join("shared.mcap");
    for _ in 0..3 {
        let children: Vec<Child> = durations
            .iter()
            .map(|dur| {
                bin()
                    .args([
                        "run",
                        SCENE,
                        "--duration",
                        dur,
                        "--mcap",
                        &s(&target),
                        "--force",
                        "--quiet",
                    ])
                    .stdout(Stdio::null())
                    .stderr(Stdio::null())
                    .spawn()
                    .expect("spawn")
            })
            .collect();
        for mut c in children {
            assert!(wait_for(&mut c, Duration::from_secs(60)).success());
        }
        let got = std::fs::read(&target).expect("the target");
        assert!(
            got == references[0] || got == references[1],
            "the target is neither complete file ({} bytes)",
            got.len()
        );
        let mut left = entries(d);
        left.retain(|n| n.contains(".partial-"));
        assert!(left.is_empty(), "{left:?}");
    }
}

#[test]
fn two_shards_at_once_merge_into_the_sequential_result() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let part = |tag: &str, i: usize| s(&d.join(format!("{tag}{i}.json")));
    for i in 1..=2 {
        let o = mountsim(&[
            "design",
            SPEC,
            "--shard",
            &format!("{i}/2"),
            "--candidates-out",
            &part("seq", i),
            "--quiet",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let children: Vec<Child> = (1..=2)
        .map(|i| {
            bin()
                .args([
                    "design",
                    SPEC,
                    "--shard",
                    &format!("{i}/2"),
                    "--candidates-out",
                    &part("par", i),
                    "--quiet",
                ])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .expect("spawn")
        })
        .collect();
    for mut c in children {
        assert!(wait_for(&mut c, Duration::from_secs(120)).success());
    }
    for tag in ["seq", "par"] {
        let o = mountsim(&[
            "merge",
            &part(tag, 1),
            &part(tag, 2),
            "--out",
            &s(&d.join(format!("{tag}-merged.json"))),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert_eq!(
        std::fs::read(d.join("seq-merged.json")).expect("seq"),
        std::fs::read(d.join("par-merged.json")).expect("par")
    );
}

#[test]
fn absurd_runs_are_refused_before_they_start_with_the_estimate() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mcap = dir.path().join("huge.mcap");
    let start = Instant::now();
    let o = mountsim(&[
        "run",
        SCENE,
        "--duration",
        "1e6",
        "--nodes",
        "--mcap",
        &s(&mcap),
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("would write about"), "{err}");
    assert!(err.contains("pass --allow-large if you mean it"), "{err}");
    assert!(entries(dir.path()).is_empty());
    // Without outputs, the computing time alone.
    let o = mountsim(&["run", SCENE, "--duration", "1e6"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("h of computing"), "{err}");
    assert!(start.elapsed() < Duration::from_secs(10));

    // --allow-large starts it (stopped by a signal here, with a valid recording).
    let mut child = bin()
        .args([
            "run",
            SCENE,
            "--duration",
            "1e6",
            "--mcap",
            &s(&mcap),
            "--allow-large",
        ])
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .expect("spawn");
    wait_for_partial(dir.path(), 100_000, &mut child);
    kill(&child, "TERM");
    let (status, err) = output_of(child, Duration::from_secs(30));
    assert_eq!(status.code(), Some(143), "{err}");
    assert_eq!(
        McapFile::read(&mcap).expect("valid").status(),
        "interrupted"
    );
}

#[test]
fn a_plot_of_an_unknown_format_is_refused_before_any_work() {
    let dir = tempfile::tempdir().expect("temp dir");
    let pdf = s(&dir.path().join("figure.pdf"));
    const RUNUP: &str = "scenes/standard-plain-runup.json";
    let cases: [&[&str]; 9] = [
        &["bands", MOUNT, "--plot", &pdf],
        &["frf", MOUNT, "--plot", &pdf],
        &["material", MOUNT, "--plot", &pdf],
        &["campbell", RUNUP, "--plot", &pdf],
        &["orders", RUNUP, "--plot", &pdf],
        &[
            "steady",
            SCENE,
            "--rpm-range",
            "1000:6000:10",
            "--plot",
            &pdf,
        ],
        &[
            "compare",
            "scenes/compare-plain-vs-periodic.json",
            "--plot",
            &pdf,
        ],
        &[
            "design",
            "scenes/design-standard.json",
            "--quiet",
            "--plot",
            &pdf,
        ],
        &[
            "disorder",
            MOUNT,
            "--sigma",
            "0.05",
            "--samples",
            "100000",
            "--plot",
            &pdf,
        ],
    ];
    for args in cases {
        let start = Instant::now();
        let o = mountsim(args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert_eq!(
            err.trim(),
            format!("error: --plot: the plot's extension must be .svg or .png (got \"{pdf}\")"),
            "{args:?}"
        );
        // The long ones (compare, design, disorder, the run-ups of campbell and orders)
        // take many seconds when they run.
        assert!(
            start.elapsed() < Duration::from_secs(3),
            "{args:?}: {:?}",
            start.elapsed()
        );
        assert!(entries(dir.path()).is_empty());
    }
}

#[test]
fn outputs_are_ordinary_files_created_under_the_umask() {
    use std::os::unix::fs::PermissionsExt as _;
    let dir = tempfile::tempdir().expect("temp dir");
    let mcap = dir.path().join("x.mcap");
    let o = Command::new("bash")
        .arg("-c")
        .arg("umask 022; exec \"$@\"")
        .arg("umask")
        .arg(env!("CARGO_BIN_EXE_mountsim"))
        .args([
            "run",
            SCENE,
            "--duration",
            "0.01",
            "--quiet",
            "--mcap",
            &s(&mcap),
        ])
        .current_dir(common::root())
        .output()
        .expect("bash runs");
    assert!(o.status.success(), "{}", stderr(&o));
    let mode = std::fs::metadata(&mcap)
        .expect("the file")
        .permissions()
        .mode()
        & 0o777;
    assert_eq!(mode, 0o644, "{mode:o}: not a private temporary file's 0600");
}
