//! A progress spinner on stderr for long runs.

use std::io::IsTerminal;
use std::time::Instant;

/// A spinner on stderr that appears once a run has taken a second, and only
/// when stderr is a terminal (silent in pipelines, make logs and CI, and
/// inside [`crate::quietly`]).
pub struct Spinner {
    start: Instant,
    bar: Option<indicatif::ProgressBar>,
    enabled: bool,
}

impl Spinner {
    /// Starts the clock.
    pub fn new() -> Self {
        Self {
            start: Instant::now(),
            bar: None,
            enabled: std::io::stderr().is_terminal() && !crate::is_quiet(),
        }
    }

    /// Shows `message` (built only when the spinner is visible).
    pub fn tick(&mut self, message: impl FnOnce() -> String) {
        if !self.enabled {
            return;
        }
        if self.bar.is_none() && self.start.elapsed().as_secs_f64() > 1.0 {
            let bar = indicatif::ProgressBar::new_spinner();
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            self.bar = Some(bar);
        }
        if let Some(bar) = &self.bar {
            bar.set_message(message());
            bar.tick();
        }
    }

    /// Removes the spinner.
    pub fn finish(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}

impl Default for Spinner {
    fn default() -> Self {
        Self::new()
    }
}

impl Drop for Spinner {
    fn drop(&mut self) {
        self.finish();
    }
}
