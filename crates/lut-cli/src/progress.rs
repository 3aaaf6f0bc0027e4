//! What a batch tells the user while it runs: a progress bar (count, rate, ETA) when standard
//! error is a terminal, a line per file with `--verbose`, otherwise nothing until the summary.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::{IsTerminal, Write};
use std::sync::Mutex;

/// The messages of one batch, safe to use from many threads.
pub struct Reporter {
    bar: Option<ProgressBar>,
    verbose: bool,
    log: Mutex<Box<dyn Write + Send>>,
}

impl Reporter {
    /// A reporter for `total` files writing to standard error: with a bar if it is a terminal.
    pub fn new(total: usize, verbose: bool) -> Self {
        let stderr = std::io::stderr();
        let bar = stderr.is_terminal().then(|| {
            let bar =
                ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr());
            bar.set_style(
                ProgressStyle::with_template(
                    "{bar:40} {pos}/{len} photos, {rate}, {eta} left  {msg}",
                )
                .expect("the template is valid")
                .with_key(
                    "rate",
                    |state: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                        let _ = write!(w, "{:.2} photos/s", state.per_sec());
                    },
                ),
            );
            bar
        });
        Reporter {
            bar,
            verbose,
            log: Mutex::new(Box::new(stderr)),
        }
    }

    /// Writes a line above the bar (or to standard error).
    pub fn line(&self, text: &str) {
        let write = || {
            let mut log = self.log.lock().unwrap_or_else(|e| e.into_inner());
            // A closed standard error must not stop the batch.
            let _ = writeln!(log, "{text}");
        };
        match &self.bar {
            Some(bar) => bar.suspend(write),
            None => write(),
        }
    }

    /// A line that only `--verbose` shows.
    pub fn detail(&self, text: &str) {
        if self.verbose {
            self.line(text);
        }
    }

    /// A failure, shown as it happens above the bar or with `--verbose` (the summary lists
    /// every failure again).
    pub fn failure(&self, text: &str) {
        if self.verbose || self.bar.is_some() {
            self.line(text);
        }
    }

    /// Moves the bar on by one file.
    pub fn advance(&self) {
        if let Some(bar) = &self.bar {
            bar.inc(1);
        }
    }

    /// Shows what the bar waits for (e.g. building a map).
    pub fn status(&self, text: &str) {
        if let Some(bar) = &self.bar {
            bar.set_message(text.to_string());
        }
    }

    /// Removes the bar, before the summary.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
