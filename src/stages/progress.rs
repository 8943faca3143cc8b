//! Progress of long stages (hidden with --quiet): a bar on a terminal, whose message is the current
//! item; otherwise (a log, a pipe, a batch job) one line per finished item on stderr.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, Ordering};

/// Progress over a known number of items.
pub struct Progress {
    bar: ProgressBar,
    /// Print one line per item (stderr is not a terminal and not quiet).
    lines: bool,
    what: String,
    n: u64,
    done: AtomicU64,
    failed: AtomicU64,
}

impl Progress {
    /// Progress of `n` items labelled `what`, on stderr unless `quiet`.
    pub fn new(n: u64, what: &str, quiet: bool) -> Self {
        let terminal = std::io::stderr().is_terminal();
        let bar = ProgressBar::with_draw_target(
            Some(n),
            if quiet || !terminal {
                ProgressDrawTarget::hidden()
            } else {
                ProgressDrawTarget::stderr()
            },
        );
        if let Ok(style) =
            ProgressStyle::with_template("{prefix:>8} [{bar:30}] {pos}/{len} {msg} ({elapsed}, eta {eta})")
        {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_prefix(what.to_string());
        Progress {
            bar,
            lines: !quiet && !terminal,
            what: what.to_string(),
            n,
            done: AtomicU64::new(0),
            failed: AtomicU64::new(0),
        }
    }

    /// One item done.
    pub fn tick(&self, msg: &str) {
        self.finished(msg, false);
    }

    /// One item done, `failed` or not; the count of failures shows beside the item once there is one.
    pub fn finished(&self, msg: &str, failed: bool) {
        let failures = self.failed.fetch_add(u64::from(failed), Ordering::SeqCst) + u64::from(failed);
        let msg = match failures {
            0 => msg.to_string(),
            f => format!("{msg} [{f} failed]"),
        };
        self.bar.set_message(msg.clone());
        self.bar.inc(1);
        let done = self.done.fetch_add(1, Ordering::SeqCst) + 1;
        if self.lines {
            eprintln!(
                "{} {done}/{} {msg} ({:.0} s, eta {:.0} s)",
                self.what,
                self.n,
                self.bar.elapsed().as_secs_f64(),
                self.bar.eta().as_secs_f64()
            );
        }
    }

    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
