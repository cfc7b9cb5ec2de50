//! A progress bar on standard error, for runs long enough to want one.

use std::io::IsTerminal;
use std::ops::ControlFlow;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};
use integrator::{Observer, State};

/// Shows a bar once a run has lasted a second, when standard error is a terminal.
pub struct Progress {
    steps: u64,
    start: Instant,
    bar: Option<ProgressBar>,
    enabled: bool,
}

/// Grid points between two looks at the clock.
const STRIDE: u64 = 4096;

impl Progress {
    pub fn new(steps: u64) -> Self {
        Self {
            steps,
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

impl<R: ?Sized> Observer<R> for Progress {
    fn step(&mut self, _system: &R, step: u64, _state: &State<'_>) -> ControlFlow<()> {
        if !self.enabled || !step.is_multiple_of(STRIDE) {
            return ControlFlow::Continue(());
        }
        match &self.bar {
            Some(bar) => {
                bar.set_position(step);
                // Remaining time at the mean rate so far.
                let elapsed = self.start.elapsed().as_secs_f64();
                let eta = elapsed * (self.steps - step.min(self.steps)) as f64 / step.max(1) as f64;
                bar.set_message(format!(", {eta:.0} s left"));
            }
            None if self.start.elapsed() > Duration::from_secs(1) => {
                let bar = ProgressBar::new(self.steps).with_elapsed(self.start.elapsed());
                bar.set_style(
                    ProgressStyle::with_template(
                        "{elapsed_precise} [{bar:30}] {percent:>3}% of {len} steps{msg}",
                    )
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
                );
                bar.set_position(step);
                self.bar = Some(bar);
            }
            None => {}
        }
        ControlFlow::Continue(())
    }
}
