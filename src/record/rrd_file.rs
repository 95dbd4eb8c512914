//! An `.rrd` file sink that reports every write error.
//!
//! Rerun's own file sink writes on a thread of its own and only logs a failed write (a full
//! disk, an I/O error) or a failed footer: the recording stream never hears of it, so a
//! truncated file would be taken for a complete one. This sink encodes each message with
//! Rerun's encoder (the same stream header, compression and footer as `rerun`'s `save`) into
//! a buffered file, keeps the first error, fails every later flush with it, and has
//! [`RrdFileHandle::finish`] write the footer and flush, returning any error. It runs on the
//! recording stream's sending thread, not on the simulation's.

use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::path::Path;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use rerun::external::re_log_encoding::{CrateVersion, Encoder, EncodingOptions};
use rerun::log::LogMsg;
use rerun::sink::{LogSink, SinkFlushError};

/// The encoder and the first error.
struct State {
    encoder: Option<Encoder<BufWriter<File>>>,
    error: Option<String>,
}

/// The sink given to the recording stream.
pub struct RrdFileSink {
    state: Arc<Mutex<State>>,
}

/// What the recorder keeps to finish the file and learn whether it is whole.
pub struct RrdFileHandle {
    state: Arc<Mutex<State>>,
}

/// Creates the file at `path` (truncating it) and writes the stream header.
pub fn create(path: &Path) -> std::io::Result<(RrdFileSink, RrdFileHandle)> {
    let file = File::create(path)?;
    let encoder = Encoder::new_eager(
        CrateVersion::LOCAL,
        EncodingOptions::PROTOBUF_COMPRESSED,
        BufWriter::new(file),
    )
    .map_err(std::io::Error::other)?;
    let state = Arc::new(Mutex::new(State {
        encoder: Some(encoder),
        error: None,
    }));
    Ok((
        RrdFileSink {
            state: state.clone(),
        },
        RrdFileHandle { state },
    ))
}

fn lock(state: &Mutex<State>) -> MutexGuard<'_, State> {
    // A panic while encoding leaves the state as it was: keep using it.
    state.lock().unwrap_or_else(|e| e.into_inner())
}

/// The text of an encoder error: the OS's message for an I/O failure.
fn reason(e: &rerun::external::re_log_encoding::EncodeError) -> String {
    use std::error::Error as _;
    match e.source() {
        Some(io) if io.is::<std::io::Error>() => io.to_string(),
        _ => e.to_string(),
    }
}

impl LogSink for RrdFileSink {
    fn send(&self, msg: LogMsg) {
        let mut state = lock(&self.state);
        if state.error.is_some() {
            return;
        }
        let result = match state.encoder.as_mut() {
            Some(encoder) => encoder.append(&msg).map(|_| ()).map_err(|e| reason(&e)),
            None => Err("the file was already finished".to_string()),
        };
        if let Err(e) = result {
            state.error = Some(e);
        }
    }

    fn flush_blocking(&self, _timeout: Duration) -> Result<(), SinkFlushError> {
        let mut state = lock(&self.state);
        if let Some(e) = &state.error {
            return Err(SinkFlushError::failed(e.clone()));
        }
        let result = match state.encoder.as_mut() {
            Some(encoder) => encoder.flush_blocking().map_err(|e| reason(&e)),
            // Finished: everything was written by `finish`.
            None => Ok(()),
        };
        result.map_err(|e| {
            state.error = Some(e.clone());
            SinkFlushError::failed(e)
        })
    }
}

impl RrdFileHandle {
    /// The first write error so far, if any.
    pub fn error(&self) -> Option<String> {
        lock(&self.state).error.clone()
    }

    /// Writes the footer and flushes the file; the first error of the whole recording, if
    /// any. Later calls return the same answer.
    pub fn finish(&self) -> Result<(), String> {
        let mut state = lock(&self.state);
        if let Some(mut encoder) = state.encoder.take() {
            if state.error.is_none() {
                let result = encoder
                    .finish()
                    .map_err(|e| reason(&e))
                    .and_then(|()| encoder.into_inner().map_err(|e| reason(&e)))
                    .and_then(|buffered| {
                        buffered
                            .into_inner()
                            .map_err(|e| e.into_error().to_string())
                    })
                    .and_then(|mut file| file.flush().map_err(|e| e.to_string()));
                if let Err(e) = result {
                    state.error = Some(e);
                }
            }
        }
        match &state.error {
            Some(e) => Err(e.clone()),
            None => Ok(()),
        }
    }
}
