//! What a run prints while it steps: on a terminal, a progress bar once the run has lasted a
//! couple of seconds; otherwise a log line every few seconds; with `--quiet`, nothing.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use indicatif::{HumanDuration, ProgressBar, ProgressDrawTarget, ProgressStyle};
use sph_core::View;

/// How long a run goes before the bar appears.
const BAR_AFTER: Duration = Duration::from_secs(2);
/// Seconds between updates of the bar.
const BAR_EVERY: Duration = Duration::from_millis(100);
/// Seconds between log lines.
const LOG_EVERY: Duration = Duration::from_secs(5);
/// Positions of the bar from start to end time.
const BAR_LENGTH: u64 = 1000;

enum Mode {
    Quiet,
    Bar(Option<ProgressBar>),
    Log,
}

/// The progress display of one run.
pub struct Progress {
    mode: Mode,
    start: Instant,
    last: Instant,
    steps0: u64,
}

impl Progress {
    /// A display for a run starting now, after `steps` steps.
    pub fn new(quiet: bool, steps: u64) -> Self {
        let mode = if quiet {
            Mode::Quiet
        } else if std::io::stderr().is_terminal() {
            Mode::Bar(None)
        } else {
            Mode::Log
        };
        let now = Instant::now();
        Self {
            mode,
            start: now,
            last: now,
            steps0: steps,
        }
    }

    /// Shows the state after a step.
    pub fn update(&mut self, view: &dyn View) {
        let now = Instant::now();
        let due = match &self.mode {
            Mode::Quiet => return,
            Mode::Bar(_) => now - self.start >= BAR_AFTER && now - self.last >= BAR_EVERY,
            Mode::Log => now - self.last >= LOG_EVERY,
        };
        if !due {
            return;
        }
        self.last = now;
        let fraction = (view.time() / view.t_end()).clamp(0.0, 1.0);
        let line = self.line(view, fraction, (now - self.start).as_secs_f64());
        match &mut self.mode {
            Mode::Bar(bar) => {
                let bar = bar.get_or_insert_with(|| {
                    let style = ProgressStyle::with_template("{bar:30} {percent:>3}% {msg}").expect("the template is valid");
                    ProgressBar::with_draw_target(Some(BAR_LENGTH), ProgressDrawTarget::stderr()).with_style(style)
                });
                bar.set_position((fraction * BAR_LENGTH as f64) as u64);
                bar.set_message(line);
            }
            Mode::Log => eprintln!("  {:.0} %: {line}", 100.0 * fraction),
            Mode::Quiet => {}
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        if let Mode::Bar(Some(bar)) = &self.mode {
            bar.finish_and_clear();
        }
    }

    /// t / t_end, steps and steps per second, dt and what limits it, time left.
    fn line(&self, view: &dyn View, fraction: f64, elapsed: f64) -> String {
        let steps = view.steps();
        let rate = (steps - self.steps0) as f64 / elapsed.max(1e-9);
        let (dt, limit) = view.last_dt();
        let left = if fraction > 0.0 {
            HumanDuration(Duration::from_secs_f64(elapsed * (1.0 - fraction) / fraction)).to_string()
        } else {
            "?".into()
        };
        format!(
            "t = {:.4e} / {:.4e} s, {steps} steps, {rate:.3e} steps/s, dt = {dt:.3e} s ({limit}), {left} left",
            view.time(),
            view.t_end()
        )
    }
}
