//! SIGINT, SIGTERM and SIGHUP: what the command line does with them.
//!
//! - **During a simulation** (`run`, `check`: the span a [`Cooperative`] guard covers), the
//!   first signal asks the run to stop at the next recorded sample. The recorders are then
//!   finished as for any other end of a run, so the recordings are complete and readable and
//!   say inside that the run was interrupted, and at what time. The command exits with
//!   `128 + signal` (130 for SIGINT, 143 for SIGTERM, 129 for SIGHUP).
//! - **A second signal**, or a signal at any other time (loading, `compare`, `design`, the
//!   frequency-domain commands), stops the process at once: every temporary output file
//!   registered by [`super::output::OutputFile`] is removed first, so no incomplete file
//!   is left under any name, and the exit code is again `128 + signal`. Files already
//!   moved into place are complete and stay.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};
use std::sync::{Mutex, Once};

use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};

static INTERRUPT: AtomicBool = AtomicBool::new(false);
static SIGNAL: AtomicI32 = AtomicI32::new(0);
static COOPERATIVE: AtomicBool = AtomicBool::new(false);
static PARTIALS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
static INSTALL: Once = Once::new();

/// Installs the handler thread (once per process). A failure to install it is reported as
/// a warning: the signals then keep their default action.
pub fn install() {
    INSTALL.call_once(|| {
        let signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]);
        match signals {
            Ok(mut signals) => {
                let spawned = std::thread::Builder::new()
                    .name("signals".into())
                    .spawn(move || {
                        for signal in signals.forever() {
                            on_signal(signal);
                        }
                    });
                if let Err(e) = spawned {
                    eprintln!("warning: cannot watch for signals ({e}); Ctrl-C will stop mountsim without cleaning up");
                }
            }
            Err(e) => {
                eprintln!("warning: cannot watch for signals ({e}); Ctrl-C will stop mountsim without cleaning up");
            }
        }
    });
}

/// The flag a cooperative run polls.
pub fn interrupt_flag() -> &'static AtomicBool {
    &INTERRUPT
}

/// The last signal received, if any.
pub fn received() -> Option<i32> {
    match SIGNAL.load(Ordering::SeqCst) {
        0 => None,
        s => Some(s),
    }
}

/// The conventional exit code of a process stopped by `signal`.
pub fn exit_code(signal: i32) -> u8 {
    u8::try_from(128 + signal).unwrap_or(255)
}

/// While alive, the first signal only sets [`interrupt_flag`] instead of stopping the
/// process.
#[derive(Debug)]
pub struct Cooperative(());

impl Cooperative {
    /// Starts a span in which the work polls [`interrupt_flag`].
    pub fn begin() -> Self {
        COOPERATIVE.store(true, Ordering::SeqCst);
        Cooperative(())
    }
}

impl Drop for Cooperative {
    fn drop(&mut self) {
        COOPERATIVE.store(false, Ordering::SeqCst);
    }
}

/// Adds a temporary file to those removed when a signal stops the process.
pub fn register_partial(path: &Path) {
    partials().push(path.to_path_buf());
}

/// Removes a temporary file from the list (it was moved into place or removed).
pub fn unregister_partial(path: &Path) {
    let mut list = partials();
    if let Some(i) = list.iter().position(|p| p == path) {
        list.swap_remove(i);
    }
}

fn partials() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    // A panic elsewhere while holding the lock leaves the list as valid as before.
    PARTIALS.lock().unwrap_or_else(|e| e.into_inner())
}

fn name(signal: i32) -> &'static str {
    match signal {
        SIGINT => "SIGINT",
        SIGTERM => "SIGTERM",
        SIGHUP => "SIGHUP",
        _ => "signal",
    }
}

fn on_signal(signal: i32) {
    SIGNAL.store(signal, Ordering::SeqCst);
    if COOPERATIVE.load(Ordering::SeqCst) && !INTERRUPT.swap(true, Ordering::SeqCst) {
        eprintln!(
            "\nmountsim: {}: stopping at the next recorded sample; the recordings are finished and marked as interrupted (send it again to stop at once and keep no incomplete file)",
            name(signal)
        );
        return;
    }
    let list = partials();
    let mut removed = 0;
    for p in list.iter() {
        if std::fs::remove_file(p).is_ok() {
            removed += 1;
        }
    }
    eprintln!(
        "\nmountsim: {}: stopped; {removed} incomplete output file(s) removed",
        name(signal)
    );
    // The lock is held to the end, so that no temporary file is created or moved after
    // the list was cleaned.
    std::process::exit(i32::from(exit_code(signal)));
}
