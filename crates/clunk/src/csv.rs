//! The time-history CSV, written row by row as the grid points arrive.

use std::io::{self, Write};
use std::ops::ControlFlow;

use drivetrain::Drivetrain;
use integrator::{Event, Observer, State};

/// Writes `t`, then `<dof>.u,<dof>.v,<dof>.a` per DOF and `<mesh>.delta,<mesh>.contact,<mesh>.force`
/// per mesh, every `every`-th step and the last (the one that reaches `t_end`), and a row at every
/// located event (its `t` between steps); floats in shortest round-trip form.
/// A write error stops the run and is kept for the caller.
pub struct CsvWriter<W: Write> {
    out: W,
    every: u64,
    t_end: f64,
    rows: u64,
    last_t: Option<f64>,
    error: Option<io::Error>,
    line: Vec<u8>,
    num: ryu::Buffer,
}

impl<W: Write> CsvWriter<W> {
    /// A writer of steps `0, every, 2 every, ...` and of the one that reaches `t_end`.
    pub fn new(out: W, every: u64, t_end: f64) -> Self {
        Self {
            out,
            every,
            t_end,
            rows: 0,
            last_t: None,
            error: None,
            line: Vec::with_capacity(256),
            num: ryu::Buffer::new(),
        }
    }

    /// Rows written so far and the time of the last one.
    pub fn written(&self) -> (u64, Option<f64>) {
        (self.rows, self.last_t)
    }

    /// Flushes and returns the sink, or the first write error.
    pub fn finish(mut self) -> io::Result<W> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.out.flush()?;
        Ok(self.out)
    }

    fn push(&mut self, x: f64) {
        self.line.push(b',');
        self.line
            .extend_from_slice(self.num.format_finite(x).as_bytes());
    }

    fn write_line(&mut self) -> ControlFlow<()> {
        self.line.push(b'\n');
        match self.out.write_all(&self.line) {
            Ok(()) => ControlFlow::Continue(()),
            Err(e) => {
                self.error = Some(e);
                ControlFlow::Break(())
            }
        }
    }

    fn row(&mut self, system: &Drivetrain, state: &State<'_>) -> ControlFlow<()> {
        self.line.clear();
        self.line
            .extend_from_slice(self.num.format_finite(state.t).as_bytes());
        for i in 0..state.u.len() {
            self.push(state.u[i]);
            self.push(state.v[i]);
            self.push(state.a[i]);
        }
        for m in 0..system.mesh_names().len() {
            let r = system.mesh_in(m, state.regime, state.u, state.v);
            self.push(r.delta);
            self.line.extend_from_slice(match r.contact.as_i8() {
                -1 => b",-1",
                0 => b",0",
                _ => b",1",
            });
            self.push(r.force);
        }
        self.rows += 1;
        self.last_t = Some(state.t);
        self.write_line()
    }
}

impl<W: Write> Observer<&Drivetrain> for CsvWriter<W> {
    fn initial(&mut self, system: &&Drivetrain, state: &State<'_>) -> ControlFlow<()> {
        if self.every == 0 {
            return ControlFlow::Continue(());
        }
        self.line.clear();
        self.line.push(b't');
        for d in system.dof_names() {
            for q in ["u", "v", "a"] {
                self.line.extend_from_slice(format!(",{d}.{q}").as_bytes());
            }
        }
        for m in system.mesh_names() {
            for q in ["delta", "contact", "force"] {
                self.line.extend_from_slice(format!(",{m}.{q}").as_bytes());
            }
        }
        self.write_line()?;
        self.row(system, state)
    }

    fn step(&mut self, system: &&Drivetrain, step: u64, state: &State<'_>) -> ControlFlow<()> {
        if self.every == 0 || (!step.is_multiple_of(self.every) && state.t < self.t_end) {
            return ControlFlow::Continue(());
        }
        self.row(system, state)
    }

    fn event(
        &mut self,
        system: &&Drivetrain,
        _event: &Event,
        state: &State<'_>,
    ) -> ControlFlow<()> {
        if self.every == 0 {
            return ControlFlow::Continue(());
        }
        self.row(system, state)
    }
}
