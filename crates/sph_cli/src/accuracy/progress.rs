//! A progress bar on stderr: redrawn in place on a terminal, one line per update otherwise.

use std::io::{IsTerminal, Write};
use std::time::Instant;

/// A progress bar over an amount of estimated work.
pub struct Bar {
    total: f64,
    done: f64,
    start: Instant,
    enabled: bool,
    tty: bool,
}

fn clock(s: f64) -> String {
    let s = s.max(0.0).round() as u64;
    format!("{}:{:02}", s / 60, s % 60)
}

impl Bar {
    /// A bar over `total` units of work; `enabled = false` draws nothing.
    pub fn new(total: f64, enabled: bool) -> Self {
        Self {
            total: total.max(1e-9),
            done: 0.0,
            start: Instant::now(),
            enabled,
            tty: std::io::stderr().is_terminal(),
        }
    }

    /// Draws the bar with a message.
    pub fn draw(&mut self, msg: &str) {
        if !self.enabled {
            return;
        }
        let frac = (self.done / self.total).clamp(0.0, 1.0);
        let width = 30;
        let filled = (frac * width as f64).round() as usize;
        let elapsed = self.start.elapsed().as_secs_f64();
        let eta = if frac > 0.02 {
            format!("eta ~{}", clock(elapsed * (1.0 - frac) / frac))
        } else {
            "eta ?".into()
        };
        let line = format!(
            "[{}{}] {:>3.0}% {} {eta}  {msg}",
            "#".repeat(filled),
            "-".repeat(width - filled),
            frac * 100.0,
            clock(elapsed),
        );
        let mut err = std::io::stderr().lock();
        if self.tty {
            let _ = write!(err, "\r\x1b[2K{line}");
        } else {
            let _ = writeln!(err, "{line}");
        }
        let _ = err.flush();
    }

    /// Marks `work` units as done.
    pub fn advance(&mut self, work: f64) {
        self.done += work;
    }

    /// Prints a note on its own line (the bar is redrawn by the next `draw`).
    pub fn note(&mut self, msg: &str) {
        if !self.enabled {
            return;
        }
        let mut err = std::io::stderr().lock();
        if self.tty {
            let _ = writeln!(err, "\r\x1b[2K{msg}");
        } else {
            let _ = writeln!(err, "{msg}");
        }
    }

    /// Draws the full bar and ends its line.
    pub fn finish(&mut self) {
        self.done = self.total;
        self.draw("done");
        if self.enabled && self.tty {
            eprintln!();
        }
    }
}
