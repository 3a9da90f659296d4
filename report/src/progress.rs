//! Progress of long runs: an indicatif bar on a terminal; where stderr is not
//! one (nohup, CI, a pipe), a plain line at every tenth of the way, so logs
//! still show how far a run has come.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;

/// Steps of the bar: it counts in thousandths.
const STEPS: u64 = 1000;

/// A progress bar for one phase of a run.
pub struct Progress {
    bar: ProgressBar,
    name: &'static str,
    terminal: bool,
    /// Last tenth printed as a plain line.
    tenth: u64,
}

impl Progress {
    /// A bar named `name` (e.g. "settling").
    pub fn new(name: &'static str) -> Self {
        let template = format!(
            "{name} {{bar:40}} {{percent:>3}} %, {{msg}} [{{elapsed_precise}}, eta {{eta}}]"
        );
        let style = ProgressStyle::with_template(&template)
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");
        Self {
            bar: ProgressBar::new(STEPS).with_style(style),
            name,
            terminal: std::io::stderr().is_terminal(),
            tenth: 0,
        }
    }

    /// Sets the fraction done (clamped to [0, 1]) and the message.
    pub fn update(&mut self, done: f64, message: String) {
        let position = (done.clamp(0.0, 1.0) * STEPS as f64) as u64;
        if self.terminal {
            self.bar.set_position(position);
            self.bar.set_message(message);
        } else if position / 100 > self.tenth {
            self.tenth = position / 100;
            eprintln!("{} {:>3} %: {message}", self.name, self.tenth * 10);
        }
    }

    /// Removes the bar.
    pub fn finish(self) {
        self.bar.finish_and_clear();
    }
}
