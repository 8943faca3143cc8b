//! Progress bars for long stages (hidden with --quiet); the current item is the bar's message.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A progress bar over a known number of items.
pub struct Progress {
    bar: ProgressBar,
}

impl Progress {
    /// A bar of `n` items labelled `what`; drawn on stderr unless `quiet`.
    pub fn new(n: u64, what: &str, quiet: bool) -> Self {
        let bar = ProgressBar::with_draw_target(
            Some(n),
            if quiet {
                ProgressDrawTarget::hidden()
            } else {
                ProgressDrawTarget::stderr()
            },
        );
        if let Ok(style) = ProgressStyle::with_template("{prefix:>8} [{bar:30}] {pos}/{len} {msg} ({elapsed})") {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_prefix(what.to_string());
        Progress { bar }
    }

    /// One item done.
    pub fn tick(&self, msg: &str) {
        self.bar.set_message(msg.to_string());
        self.bar.inc(1);
    }

    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
