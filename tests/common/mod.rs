//! Helpers shared by the integration tests: the binary, the repository root, and readers of
//! the files mountsim writes. Each test crate uses a part of them.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root.
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The `mountsim` binary, run from the repository root.
pub fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_mountsim"));
    c.current_dir(root());
    c
}

/// Runs the binary with `args` to the end.
pub fn mountsim(args: &[&str]) -> Output {
    bin().args(args).output().expect("the binary runs")
}

/// Standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The files in `dir`, sorted by name.
pub fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("a folder")
        .map(|e| {
            e.expect("an entry")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    names.sort();
    names
}

/// A whole MCAP file, as the `mcap` crate reads it: its summary, the message counts per
/// topic, and its metadata records.
#[derive(Debug)]
pub struct McapFile {
    /// Messages per topic.
    pub counts: BTreeMap<String, u64>,
    /// Metadata records by name.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
}

impl McapFile {
    /// Reads and checks `path`: the summary section is there, every message can be read,
    /// and the counts of the statistics record equal the messages read.
    pub fn read(path: &Path) -> Result<McapFile, String> {
        let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let summary = mcap::Summary::read(&bytes)
            .map_err(|e| format!("{}: {e}", path.display()))?
            .ok_or_else(|| format!("{}: no summary section", path.display()))?;
        let mut counts = BTreeMap::new();
        for message in mcap::MessageStream::new(&bytes).map_err(|e| e.to_string())? {
            let message = message.map_err(|e| format!("{}: {e}", path.display()))?;
            *counts.entry(message.channel.topic.clone()).or_insert(0) += 1;
        }
        let stats = summary
            .stats
            .as_ref()
            .ok_or_else(|| format!("{}: no statistics", path.display()))?;
        let total: u64 = counts.values().sum();
        if stats.message_count != total {
            return Err(format!(
                "{}: statistics count {} messages, the file holds {total}",
                path.display(),
                stats.message_count
            ));
        }
        let mut metadata = BTreeMap::new();
        for index in &summary.metadata_indexes {
            let m = mcap::read::metadata(&bytes, index).map_err(|e| e.to_string())?;
            metadata.insert(m.name.clone(), m.metadata);
        }
        Ok(McapFile { counts, metadata })
    }

    /// The `run` record's status (`completed`, `failed`, `interrupted`).
    pub fn status(&self) -> &str {
        self.metadata
            .get("run")
            .and_then(|m| m.get("status"))
            .map(String::as_str)
            .unwrap_or("")
    }
}

/// The messages of `topic` in an MCAP file's bytes, as JSON, in file order.
pub fn mcap_messages(bytes: &[u8], topic: &str) -> Vec<serde_json::Value> {
    mcap::MessageStream::new(bytes)
        .expect("mcap")
        .filter_map(|m| m.ok())
        .filter(|m| m.channel.topic == topic)
        .map(|m| serde_json::from_slice(&m.data).expect("json message"))
        .collect()
}

/// The metadata record `name` of an MCAP file's bytes, if it has one.
pub fn mcap_metadata(bytes: &[u8], name: &str) -> Option<BTreeMap<String, String>> {
    let summary = mcap::Summary::read(bytes)
        .expect("readable")
        .expect("a summary");
    summary
        .metadata_indexes
        .iter()
        .find(|i| i.name == name)
        .map(|i| mcap::read::metadata(bytes, i).expect("metadata").metadata)
}

/// Writes `text` to `dir/name`.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write");
    path
}

/// The description of a synthetic run for the recorder suites: `mounts`, each a uniform
/// chain of `nodes_per_mount` nodes (half masses at the ends), `rotors`, a receiver body
/// (`receiver_is_body`) or a fixed receiver, and `samples` recorded at `rate_hz`.
pub fn synthetic_run_info(
    mounts: &[&str],
    rotors: &[&str],
    nodes_per_mount: usize,
    rate_hz: f64,
    samples: usize,
    receiver_is_body: bool,
) -> mountsim::record::RunInfo {
    let elements = nodes_per_mount - 1;
    let node_masses_kg: Vec<f64> = (0..nodes_per_mount)
        .map(|n| if n == 0 || n == elements { 0.1 } else { 0.2 })
        .collect();
    mountsim::record::RunInfo {
        scene_path: "scenes/synthetic.json".into(),
        scene_text: "{\n  \"description\": \"synthetic\"\n}\n".into(),
        mount_names: mounts.iter().map(|s| s.to_string()).collect(),
        rotor_names: rotors.iter().map(|s| s.to_string()).collect(),
        receiver_is_body,
        mount_snubbers: vec![false; mounts.len()],
        chains: mounts
            .iter()
            .map(|m| mountsim::record::ChainInfo {
                mount: m.to_string(),
                element_counts: vec![elements.to_string()],
                node_masses_kg: node_masses_kg.clone(),
                stiffness_n_m: vec![1.0e5; elements],
                dashpots_n_s_m: vec![1.0; elements],
            })
            .collect(),
        record_rate_hz: rate_hz,
        duration_s: samples as f64 / rate_hz,
        version: "0.0.0-test".into(),
    }
}

/// The static shape of `linear` under an extra load on top of gravity: an upward force of
/// 400 N and a roll moment of 30 N m on the engine, and a sideways push of 50 N on the
/// receiver. Released from it, the chains start in their static shapes and the rigid-body
/// modes ring (the energy tests start there).
pub fn loaded_static_shape(linear: &mountsim::linear::LinearModel) -> nalgebra::DVector<f64> {
    let mut load = linear.gravity_load.clone();
    load[2] += 400.0;
    load[3] += 30.0;
    load[7] -= 50.0;
    linear
        .stiffness
        .clone()
        .lu()
        .solve(&load)
        .expect("the loaded static shape is solvable")
}
