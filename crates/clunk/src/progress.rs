//! A progress bar on standard error, for runs long enough to want one.

use std::io::IsTerminal;
use std::ops::ControlFlow;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};
use integrator::{Observer, Run, State};

/// Shows a bar of simulated time once a run has lasted a second, when standard error is a
/// terminal.
pub struct Progress {
    t_end: f64,
    start: Instant,
    bar: Option<ProgressBar>,
    enabled: bool,
}

/// Grid points between two looks at the clock.
const STRIDE: u64 = 4096;

impl Progress {
    /// A bar up to the run's end time `t_end` (s), which a run from the start also tells it.
    pub fn new(t_end: f64) -> Self {
        Self {
            t_end,
            start: Instant::now(),
            bar: None,
            enabled: std::io::stderr().is_terminal(),
        }
    }

    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// Positions of the bar: permille of `t_end`.
const PERMILLE: u64 = 1000;

impl<R: ?Sized> Observer<R> for Progress {
    fn initial(&mut self, _system: &R, run: &Run, _state: &State<'_>) -> ControlFlow<()> {
        self.t_end = run.t_end;
        self.start = Instant::now();
        ControlFlow::Continue(())
    }

    fn step(&mut self, _system: &R, step: u64, state: &State<'_>) -> ControlFlow<()> {
        if !self.enabled || !step.is_multiple_of(STRIDE) {
            return ControlFlow::Continue(());
        }
        let done = (state.t / self.t_end).clamp(0.0, 1.0);
        let position = (done * PERMILLE as f64) as u64;
        match &self.bar {
            Some(bar) => {
                bar.set_position(position);
                // Remaining time at the mean rate so far.
                let elapsed = self.start.elapsed().as_secs_f64();
                let eta = elapsed * (1.0 - done) / done.max(1e-9);
                bar.set_message(format!(
                    "t = {:.4} s of {} s, {eta:.0} s left",
                    state.t, self.t_end
                ));
            }
            None if self.start.elapsed() > Duration::from_secs(1) => {
                let bar = ProgressBar::new(PERMILLE).with_elapsed(self.start.elapsed());
                bar.set_style(
                    ProgressStyle::with_template(
                        "{elapsed_precise} [{bar:30}] {percent:>3}% {msg}",
                    )
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
                );
                bar.set_position(position);
                self.bar = Some(bar);
            }
            None => {}
        }
        ControlFlow::Continue(())
    }
}
