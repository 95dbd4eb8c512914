//! Progress bars on standard error: the one place that builds them. A bar is drawn only when
//! standard error is a terminal and the command was not asked to be quiet (or to print JSON).

use std::io::IsTerminal;
use std::sync::Mutex;

use indicatif::{ProgressBar, ProgressStyle};

/// Whether bars are drawn: not `quiet`, and standard error is a terminal.
pub fn shown(quiet: bool) -> bool {
    !quiet && std::io::stderr().is_terminal()
}

/// A bar of `len` steps in `template` (indicatif's syntax), hidden unless `show`.
pub fn bar(show: bool, len: u64, template: &str) -> ProgressBar {
    if !show {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template(template)
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar
}

/// The library's [`crate::progress::Progress`] as one bar per stage, labelled with the stage.
pub struct StageBars {
    show: bool,
    current: Mutex<Option<ProgressBar>>,
}

impl StageBars {
    /// Bars that are drawn only if `show`.
    pub fn new(show: bool) -> StageBars {
        StageBars {
            show,
            current: Mutex::new(None),
        }
    }

    fn current(&self) -> std::sync::MutexGuard<'_, Option<ProgressBar>> {
        // A poisoned lock only means another thread panicked while drawing: the bar is
        // still usable.
        self.current.lock().unwrap_or_else(|e| e.into_inner())
    }
}

impl crate::progress::Progress for StageBars {
    fn begin(&self, stage: &str, len: usize) {
        let bar = bar(
            self.show,
            len as u64,
            "{msg:>12} [{bar:40}] {pos}/{len} {elapsed_precise}",
        );
        bar.set_message(stage.to_string());
        if let Some(old) = self.current().replace(bar) {
            old.finish_and_clear();
        }
    }

    fn step(&self) {
        if let Some(b) = self.current().as_ref() {
            b.inc(1);
        }
    }

    fn end(&self) {
        if let Some(old) = self.current().take() {
            old.finish_and_clear();
        }
    }
}

/// A run's bar over its simulated time, hidden unless `show`, and the callback that moves it
/// ([`crate::study::Watch::progress`]); the bar counts milliseconds.
pub fn simulated_time(show: bool, duration_s: f64) -> (ProgressBar, impl Fn(f64) + Sync) {
    let bar = bar(
        show,
        (duration_s * 1000.0) as u64,
        "{bar:40} {msg} simulated, {per_sec} ms/s, ETA {eta}",
    );
    let moved = bar.clone();
    let progress = move |t: f64| {
        moved.set_position((t * 1000.0) as u64);
        moved.set_message(format!("{t:.3} s"));
    };
    (bar, progress)
}
