//! What a batch tells the user while it runs: a progress bar (count, rate, ETA) when standard
//! error is a terminal, with a bar of frames under it for each clip being corrected; a line per
//! file with `--verbose`; otherwise nothing until the summary.

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressState, ProgressStyle};
use std::io::{IsTerminal, Write};
use std::sync::Mutex;

/// The messages of one batch, safe to use from many threads.
pub struct Reporter {
    bars: Option<(MultiProgress, ProgressBar)>,
    verbose: bool,
    log: Mutex<Box<dyn Write + Send>>,
}

/// A template whose `{rate}` says how fast, in `unit` (e.g. `photos/s`).
fn with_rate(template: &str, unit: String) -> ProgressStyle {
    ProgressStyle::with_template(template)
        .expect("the template is valid")
        .with_key(
            "rate",
            move |state: &ProgressState, w: &mut dyn std::fmt::Write| {
                let _ = write!(w, "{:.2} {unit}", state.per_sec());
            },
        )
}

impl Reporter {
    /// A reporter for `total` files (`noun`: "photos", "clips" or "files") writing to standard
    /// error: with a bar if it is a terminal.
    pub fn new(total: usize, noun: &'static str, verbose: bool) -> Self {
        let stderr = std::io::stderr();
        let bars = stderr.is_terminal().then(|| {
            let multi = MultiProgress::with_draw_target(ProgressDrawTarget::stderr());
            let bar = multi.add(ProgressBar::new(total as u64));
            bar.set_style(with_rate(
                &format!("{{bar:40}} {{pos}}/{{len}} {noun}, {{rate}}, {{eta}} left  {{msg}}"),
                format!("{noun}/s"),
            ));
            (multi, bar)
        });
        Reporter {
            bars,
            verbose,
            log: Mutex::new(Box::new(stderr)),
        }
    }

    /// Writes a line above the bars (or to standard error).
    pub fn line(&self, text: &str) {
        let write = || {
            let mut log = self.log.lock().unwrap_or_else(|e| e.into_inner());
            // A closed standard error must not stop the batch.
            let _ = writeln!(log, "{text}");
        };
        match &self.bars {
            Some((multi, _)) => multi.suspend(write),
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
        if self.verbose || self.bars.is_some() {
            self.line(text);
        }
    }

    /// Moves the bar on by one file.
    pub fn advance(&self) {
        if let Some((_, bar)) = &self.bars {
            bar.inc(1);
        }
    }

    /// Shows what the bar waits for (e.g. building a map).
    pub fn status(&self, text: &str) {
        if let Some((_, bar)) = &self.bars {
            bar.set_message(text.to_string());
        }
    }

    /// A bar for the frames of the clip `name` (of `total` frames, where that is known),
    /// removed when dropped.
    pub fn frames(&self, name: &str, total: Option<u64>) -> FrameBar {
        FrameBar(self.bars.as_ref().map(|(multi, _)| {
            let bar = multi.add(match total {
                Some(total) => ProgressBar::new(total),
                None => ProgressBar::no_length(),
            });
            let template = if total.is_some() {
                "  {bar:38} {pos}/{len} frames, {rate}, {eta} left  {msg}"
            } else {
                "  {spinner} {pos} frames, {rate}  {msg}"
            };
            bar.set_style(with_rate(template, "fps".into()));
            bar.set_message(name.to_string());
            bar
        }))
    }

    /// Removes the bars, before the summary.
    pub fn finish(&self) {
        if let Some((_, bar)) = &self.bars {
            bar.finish_and_clear();
        }
    }
}

/// One clip's bar of frames.
pub struct FrameBar(Option<ProgressBar>);

impl FrameBar {
    /// One more frame done.
    pub fn advance(&self) {
        if let Some(bar) = &self.0 {
            bar.inc(1);
        }
    }
}

impl Drop for FrameBar {
    fn drop(&mut self) {
        if let Some(bar) = &self.0 {
            bar.finish_and_clear();
        }
    }
}
