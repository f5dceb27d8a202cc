//! Progress on a terminal: one line per phase of a render (refine with its pass and
//! leaves, tessellate, BVH, trace with its bands of rows), drawn on stderr only when stderr is a
//! terminal, and cleared when the phase ends. The libraries draw nothing: refinement reports
//! its passes through a callback and the integrator through [`subtrace_render::Progress`].

use std::io::IsTerminal;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};

/// Where a render job shows its phases.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    visible: bool,
}

impl Progress {
    /// Shown when stderr is a terminal, hidden otherwise (logs, pipes, CI).
    pub fn on_terminal() -> Self {
        Self {
            visible: std::io::stderr().is_terminal(),
        }
    }

    /// Never shown.
    pub fn hidden() -> Self {
        Self { visible: false }
    }

    /// A phase that has begun: a spinner with `message` until it is dropped.
    pub fn phase(&self, message: impl Into<String>) -> Phase {
        let bar = if self.visible {
            let bar = ProgressBar::new_spinner();
            bar.set_style(
                ProgressStyle::with_template("{spinner} {msg} ({elapsed})")
                    .expect("a valid template"),
            );
            bar.enable_steady_tick(Duration::from_millis(120));
            bar
        } else {
            ProgressBar::hidden()
        };
        bar.set_message(message.into());
        Phase { bar }
    }

    /// The trace phase: a bar over the frame's bands of rows.
    pub fn tiles(&self) -> Tiles {
        let bar = if self.visible {
            let bar = ProgressBar::new(0);
            bar.set_style(
                ProgressStyle::with_template(
                    "trace {bar:40} {pos}/{len} bands of rows ({eta} left)",
                )
                .expect("a valid template"),
            );
            bar
        } else {
            ProgressBar::hidden()
        };
        Tiles { bar }
    }
}

/// A phase in progress (cleared when dropped).
#[derive(Debug)]
pub struct Phase {
    bar: ProgressBar,
}

impl Phase {
    /// Replaces the phase's line.
    pub fn set_message(&self, message: impl Into<String>) {
        self.bar.set_message(message.into());
    }
}

impl Drop for Phase {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}

/// The trace phase's bar, as the integrator's [`subtrace_render::Progress`].
#[derive(Debug)]
pub struct Tiles {
    bar: ProgressBar,
}

impl subtrace_render::Progress for Tiles {
    fn start(&self, total: u64) {
        self.bar.set_length(total);
    }
    fn advance(&self, n: u64) {
        self.bar.inc(n);
    }
    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
