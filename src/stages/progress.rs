//! Progress of long stages (hidden with --quiet): a bar on a terminal, whose message names the items
//! running now; otherwise (a log, a pipe, a batch job) one line per finished item on stderr.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// Progress over a known number of items.
pub struct Progress {
    bar: ProgressBar,
    /// Print one line per item (stderr is not a terminal and not quiet).
    lines: bool,
    what: String,
    n: u64,
    done: AtomicU64,
    failed: AtomicU64,
    /// The items started and not yet finished, in start order.
    running: Mutex<Vec<String>>,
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
            running: Mutex::new(Vec::new()),
        }
    }

    /// Item `name` starts: the bar names it until it finishes.
    pub fn start(&self, name: &str) {
        let mut running = self.running.lock().unwrap_or_else(|e| e.into_inner());
        running.push(name.to_string());
        self.bar.set_message(self.message(&running));
    }

    /// Item `name` done.
    pub fn tick(&self, name: &str) {
        self.finished(name, false);
    }

    /// Item `name` done, `failed` or not; the count of failures shows once there is one.
    pub fn finished(&self, name: &str, failed: bool) {
        self.failed.fetch_add(u64::from(failed), Ordering::SeqCst);
        {
            let mut running = self.running.lock().unwrap_or_else(|e| e.into_inner());
            if let Some(k) = running.iter().position(|r| r == name) {
                running.remove(k);
            }
            self.bar.set_message(self.message(&running));
        }
        self.bar.inc(1);
        let done = self.done.fetch_add(1, Ordering::SeqCst) + 1;
        if self.lines {
            note(&format!(
                "{} {done}/{} {name}{} ({:.0} s, eta {:.0} s)",
                self.what,
                self.n,
                self.failures(),
                self.bar.elapsed().as_secs_f64(),
                self.bar.eta().as_secs_f64()
            ));
        }
    }

    /// The bar's message: the running items and the failures so far.
    fn message(&self, running: &[String]) -> String {
        format!("{}{}", running.join(", "), self.failures())
            .trim_start()
            .to_string()
    }

    fn failures(&self) -> String {
        match self.failed.load(Ordering::SeqCst) {
            0 => String::new(),
            f => format!(" [{f} failed]"),
        }
    }

    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// A progress line on stderr; a closed stderr silences it rather than stopping the run.
pub fn note(line: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "{line}");
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bar names the items running now, not the last finished, and counts failures.
    #[test]
    fn the_bar_names_the_running_items() {
        let p = Progress::new(3, "t", true);
        p.start("a");
        p.start("b");
        assert_eq!(p.bar.message(), "a, b");
        p.tick("a");
        assert_eq!(p.bar.message(), "b");
        p.finished("b", true);
        p.start("c");
        assert_eq!(p.bar.message(), "c [1 failed]");
        p.tick("c");
        assert_eq!((p.bar.position(), p.bar.message()), (3, "[1 failed]".to_string()));
    }
}
