//! What the command prints while it works: progress bars and messages on standard error, at the
//! verbosity the user chose; and the one channel to standard output (`--json` summaries,
//! `inspect`'s records), which a reader may close early.

use std::io::{IsTerminal, Write};
use std::sync::Mutex;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::progress::Progress;

/// Writes `text` and a newline to standard output. A reader that closed the pipe early (`fspa
/// inspect --json | head`) ends the output, not the program; any other write error is reported
/// on standard error.
pub fn print_out(text: impl std::fmt::Display) {
    let mut out = std::io::stdout().lock();
    if let Err(e) = writeln!(out, "{text}").and_then(|()| out.flush())
        && e.kind() != std::io::ErrorKind::BrokenPipe
    {
        eprintln!("error: cannot write to standard output: {e}");
    }
}

/// Progress bars on standard error (hidden when quiet or not a terminal); with `-v` and no
/// terminal (a log file), one line per progress message instead.
pub struct Bars {
    enabled: bool,
    log: bool,
    label: Mutex<String>,
    bar: Mutex<Option<ProgressBar>>,
}

impl Bars {
    pub fn new(enabled: bool) -> Self {
        Self::with_log(enabled, false)
    }

    /// Bars when standard error is a terminal; otherwise, when `log`, plain lines.
    pub fn with_log(enabled: bool, log: bool) -> Self {
        let terminal = std::io::stderr().is_terminal();
        Self {
            enabled: enabled && terminal,
            log: enabled && log && !terminal,
            label: Mutex::new(String::new()),
            bar: Mutex::new(None),
        }
    }
}

impl Progress for Bars {
    fn begin(&self, label: &str, total: u64) {
        if self.log
            && let Ok(mut l) = self.label.lock()
        {
            *l = label.to_string();
        }
        if !self.enabled {
            return;
        }
        let pb = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
        if let Ok(style) = ProgressStyle::with_template("{prefix:>28} [{bar:30}] {percent:>3}% {msg} ({elapsed})") {
            pb.set_style(style.progress_chars("=> "));
        }
        pb.set_prefix(label.to_string());
        if let Ok(mut b) = self.bar.lock() {
            *b = Some(pb);
        }
    }
    fn set(&self, done: u64, message: &str) {
        if self.log
            && let Ok(l) = self.label.lock()
        {
            eprintln!("         {l}: {message}");
        }
        if let Ok(b) = self.bar.lock()
            && let Some(pb) = b.as_ref()
        {
            pb.set_position(done);
            pb.set_message(message.to_string());
        }
    }
    fn finish(&self) {
        if let Ok(mut b) = self.bar.lock()
            && let Some(pb) = b.take()
        {
            pb.finish_and_clear();
        }
    }
}

/// What to say, at which verbosity.
pub struct Say {
    pub quiet: bool,
    pub verbose: bool,
}

impl Say {
    pub fn info(&self, s: impl AsRef<str>) {
        if !self.quiet {
            eprintln!("{}", s.as_ref());
        }
    }
    pub fn detail(&self, s: impl AsRef<str>) {
        if self.verbose {
            eprintln!("{}", s.as_ref());
        }
    }
}
