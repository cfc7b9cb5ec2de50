//! What a run records as the integrator reaches each point, the time history and the energy
//! account, row by row into a [`Sink`]: CSV text through any `Write` (a buffered file, standard
//! output) with [`Csv`], or columns of numbers in memory with [`Columns`] (for front ends that
//! hand arrays to their users).

use std::io::{self, Write};
use std::ops::ControlFlow;

use crate::columns::{self, Quantity};
use crate::{Drivetrain, EnergyLedger};
use integrator::{Event, Observer, Run, State, Substep};

/// Where the rows of a time history or an energy account go: a header once, then rows of
/// numbers, each with the time first.
pub trait Sink {
    /// The column names, `t` first.
    ///
    /// # Errors
    /// A write error, which stops the run.
    fn header(&mut self, names: &[String]) -> io::Result<()>;

    /// One row at time `t`: `values` (one per column after `t`), `integer[i]` telling whether
    /// `values[i]` is an integer-valued quantity (a contact state).
    ///
    /// # Errors
    /// A write error, which stops the run.
    fn row(&mut self, t: f64, values: &[f64], integer: &[bool]) -> io::Result<()>;

    /// Pushes out whatever is buffered.
    ///
    /// # Errors
    /// The write error.
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// CSV text: a header line, then floats in shortest round-trip form (what is written reads
/// back to the same `f64`), integer-valued quantities without a decimal point.
pub struct Csv<W: Write> {
    out: W,
    line: Vec<u8>,
    num: ryu::Buffer,
}

impl<W: Write> Csv<W> {
    /// CSV written to `out`.
    pub fn new(out: W) -> Self {
        Self {
            out,
            line: Vec::with_capacity(256),
            num: ryu::Buffer::new(),
        }
    }

    /// The writer, flushed.
    ///
    /// # Errors
    /// The flush's write error.
    pub fn into_inner(mut self) -> io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }

    fn push(&mut self, x: f64) {
        self.line.push(b',');
        self.line
            .extend_from_slice(self.num.format_finite(x).as_bytes());
    }

    /// An integer-valued quantity (a contact state), without a decimal point.
    fn push_integer(&mut self, x: f64) {
        match x {
            -1.0 => self.line.extend_from_slice(b",-1"),
            0.0 => self.line.extend_from_slice(b",0"),
            1.0 => self.line.extend_from_slice(b",1"),
            _ => {
                self.line.push(b',');
                // Integers of this kind are small: the shortest form of the value rounded.
                let text = format!("{}", x.round() as i64);
                self.line.extend_from_slice(text.as_bytes());
            }
        }
    }

    fn end_line(&mut self) -> io::Result<()> {
        self.line.push(b'\n');
        self.out.write_all(&self.line)
    }
}

impl<W: Write> Sink for Csv<W> {
    fn header(&mut self, names: &[String]) -> io::Result<()> {
        self.line.clear();
        self.line.extend_from_slice(names.join(",").as_bytes());
        self.end_line()
    }

    fn row(&mut self, t: f64, values: &[f64], integer: &[bool]) -> io::Result<()> {
        self.line.clear();
        self.line
            .extend_from_slice(self.num.format_finite(t).as_bytes());
        for (i, &x) in values.iter().enumerate() {
            if integer.get(i).copied().unwrap_or(false) {
                self.push_integer(x);
            } else {
                self.push(x);
            }
        }
        self.end_line()
    }

    fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}

/// Rows kept in memory as columns of `f64`, named as the CSV's header names them: the same
/// rows and the same numbers as [`Csv`] writes, without the text.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Columns {
    names: Vec<String>,
    data: Vec<Vec<f64>>,
}

impl Columns {
    /// No columns yet: the run's header names them.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// The column names, `t` first.
    #[must_use]
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The column named `name`, if there is one.
    #[must_use]
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        let i = self.names.iter().position(|n| n == name)?;
        Some(&self.data[i])
    }

    /// Rows recorded.
    #[must_use]
    pub fn rows(&self) -> usize {
        self.data.first().map_or(0, Vec::len)
    }

    /// The names and the columns, in the same order.
    #[must_use]
    pub fn into_parts(self) -> (Vec<String>, Vec<Vec<f64>>) {
        (self.names, self.data)
    }
}

impl Sink for Columns {
    fn header(&mut self, names: &[String]) -> io::Result<()> {
        self.names = names.to_vec();
        self.data = vec![Vec::new(); names.len()];
        Ok(())
    }

    fn row(&mut self, t: f64, values: &[f64], _integer: &[bool]) -> io::Result<()> {
        if values.len() + 1 != self.data.len() {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "a row of {} values for {} columns",
                    values.len() + 1,
                    self.data.len()
                ),
            ));
        }
        self.data[0].push(t);
        for (column, &x) in self.data[1..].iter_mut().zip(values) {
            column.push(x);
        }
        Ok(())
    }
}

/// Any sink behind a reference (a front end's `&mut dyn Sink`) is a sink.
impl<S: Sink + ?Sized> Sink for &mut S {
    fn header(&mut self, names: &[String]) -> io::Result<()> {
        (**self).header(names)
    }
    fn row(&mut self, t: f64, values: &[f64], integer: &[bool]) -> io::Result<()> {
        (**self).row(t, values, integer)
    }
    fn flush(&mut self) -> io::Result<()> {
        (**self).flush()
    }
}

/// A sink with the rows counted, the last row's time, and the first write error kept for the
/// caller (it stops the run).
struct Rows<S: Sink> {
    sink: S,
    rows: u64,
    last_t: Option<f64>,
    error: Option<io::Error>,
    /// The row being gathered, after `t`.
    values: Vec<f64>,
}

impl<S: Sink> Rows<S> {
    fn new(sink: S) -> Self {
        Self {
            sink,
            rows: 0,
            last_t: None,
            error: None,
            values: Vec::with_capacity(64),
        }
    }

    fn kept(&mut self, written: io::Result<()>) -> ControlFlow<()> {
        match written {
            Ok(()) => ControlFlow::Continue(()),
            Err(e) => {
                self.error = Some(e);
                ControlFlow::Break(())
            }
        }
    }

    fn header(&mut self, names: &[String]) -> ControlFlow<()> {
        let written = self.sink.header(names);
        self.kept(written)
    }

    /// Writes the row gathered in `values` at time `t`.
    fn write(&mut self, t: f64, integer: &[bool]) -> ControlFlow<()> {
        self.rows += 1;
        self.last_t = Some(t);
        let written = self.sink.row(t, &self.values, integer);
        self.kept(written)
    }

    fn flush(&mut self) -> io::Result<()> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.sink.flush()
    }

    fn finish(mut self) -> io::Result<S> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.sink.flush()?;
        Ok(self.sink)
    }
}

/// Whether grid step `step` at time `t` gets a row: every `every`-th and the one that reaches
/// `t_end`.
fn wanted(every: u64, t_end: f64, step: u64, t: f64) -> bool {
    every > 0 && (step.is_multiple_of(every) || t >= t_end)
}

/// Records `t`, then `<dof>.u,<dof>.v,<dof>.a` per DOF ([`columns::DOF`]) and every element's
/// quantities (`<mesh>.delta,<mesh>.contact,<mesh>.force` per mesh, [`columns::MESH`]), at the
/// start, every `every`-th step and the last (the one that reaches the run's end), and a row
/// at every located event (its `t` between steps) unless [`HistoryWriter::grid_only`], into a
/// [`Sink`]. Nothing at all when `every = 0`.
pub struct HistoryWriter<S: Sink> {
    rows: Rows<S>,
    every: u64,
    /// Whether located events get rows of their own.
    events: bool,
    t_end: f64,
    /// Whether each column after `t` holds integers.
    integer: Vec<bool>,
    /// Room for the internal force and the drives' reactions of a row.
    drives: (Vec<f64>, Vec<f64>),
}

/// The time history as CSV text.
pub type CsvWriter<W> = HistoryWriter<Csv<W>>;

impl<W: Write> HistoryWriter<Csv<W>> {
    /// CSV of steps `0, every, 2 every, ...` and of the one that reaches the run's end, to
    /// `out`.
    #[must_use]
    pub fn csv(out: W, every: u64) -> Self {
        Self::new(Csv::new(out), every)
    }
}

impl<S: Sink> HistoryWriter<S> {
    /// A recorder of steps `0, every, 2 every, ...` and of the one that reaches the run's end.
    #[must_use]
    pub fn new(sink: S, every: u64) -> Self {
        Self {
            rows: Rows::new(sink),
            every,
            events: true,
            t_end: f64::INFINITY,
            integer: Vec::new(),
            drives: (Vec::new(), Vec::new()),
        }
    }

    /// The same recorder without the rows of located events: grid points only.
    #[must_use]
    pub fn grid_only(mut self) -> Self {
        self.events = false;
        self
    }

    /// Rows written so far and the time of the last one.
    #[must_use]
    pub fn written(&self) -> (u64, Option<f64>) {
        (self.rows.rows, self.rows.last_t)
    }

    /// Flushes and returns the sink, or the first write error.
    ///
    /// # Errors
    /// The first write error of the run, or the flush's.
    pub fn finish(self) -> io::Result<S> {
        self.rows.finish()
    }

    fn row(&mut self, system: &Drivetrain, state: &State<'_>) -> ControlFlow<()> {
        let values = &mut self.rows.values;
        values.clear();
        for i in 0..state.u.len() {
            values.extend([state.u[i], state.v[i], state.a[i]]);
        }
        system.element_values(state, &mut |x| values.push(x));
        if system.driven() {
            let (p, r) = &mut self.drives;
            p.resize(state.u.len(), 0.0);
            r.resize(system.drive_dofs().count(), 0.0);
            system.drive_torques(state, p, r);
            values.extend_from_slice(r);
        }
        self.rows.write(state.t, &self.integer)
    }
}

impl<S: Sink> HistoryWriter<S> {
    /// The column names (after `t`) and, per column, whether it holds integers.
    fn columns(&mut self, system: &Drivetrain) -> Vec<String> {
        let dofs = system
            .dof_names()
            .iter()
            .flat_map(|d| columns::DOF.iter().map(move |q| columns::header(d, q)));
        let elements = system.element_columns();
        let drives: Vec<String> = system
            .drive_names()
            .iter()
            .map(|d| columns::header(d, &columns::TORQUE))
            .collect();
        self.integer = std::iter::repeat_n(false, 3 * system.dof_names().len())
            .chain(elements.iter().map(|(_, q): &(String, Quantity)| q.integer))
            .chain(drives.iter().map(|_| false))
            .collect();
        std::iter::once(columns::TIME.name.to_owned())
            .chain(dofs)
            .chain(elements.into_iter().map(|(name, _)| name))
            .chain(drives)
            .collect()
    }

    /// Continues a history of which an earlier part of the run wrote `rows` rows, the last at
    /// `last_t`, into a sink that holds them (`header` false) or into a new one (`header`
    /// true: the header is written first): a run resumed from a snapshot up to `t_end`.
    /// [`Observer::initial`] is not to be called.
    pub fn resume(
        &mut self,
        system: &Drivetrain,
        t_end: f64,
        rows: u64,
        last_t: Option<f64>,
        header: bool,
    ) -> ControlFlow<()> {
        self.t_end = t_end;
        self.rows.rows = rows;
        self.rows.last_t = last_t;
        if self.every == 0 {
            return ControlFlow::Continue(());
        }
        let names = self.columns(system);
        if header {
            self.rows.header(&names)?;
        }
        ControlFlow::Continue(())
    }

    /// Flushes the sink, so that every row written so far is in it.
    ///
    /// # Errors
    /// The first write error of the run, or the flush's.
    pub fn flush(&mut self) -> io::Result<()> {
        self.rows.flush()
    }
}

impl<S: Sink> Observer<Drivetrain> for HistoryWriter<S> {
    fn initial(&mut self, system: &Drivetrain, run: &Run, state: &State<'_>) -> ControlFlow<()> {
        self.t_end = run.t_end;
        if self.every == 0 {
            return ControlFlow::Continue(());
        }
        let names = self.columns(system);
        self.rows.header(&names)?;
        self.row(system, state)
    }

    fn step(&mut self, system: &Drivetrain, step: u64, state: &State<'_>) -> ControlFlow<()> {
        if !wanted(self.every, self.t_end, step, state.t) {
            return ControlFlow::Continue(());
        }
        self.row(system, state)
    }

    fn event(&mut self, system: &Drivetrain, _event: &Event, state: &State<'_>) -> ControlFlow<()> {
        if self.every == 0 || !self.events {
            return ControlFlow::Continue(());
        }
        self.row(system, state)
    }
}

/// The energy account's column names.
fn energy_names() -> Vec<String> {
    std::iter::once(&columns::TIME)
        .chain(&columns::ENERGY)
        .map(|q| q.name.to_owned())
        .collect()
}

/// Keeps the energy account of the run ([`EnergyLedger`]) and, given a sink, records it:
/// `t,kinetic,elastic,dissipated,external_work,residual` (J, [`columns::ENERGY`]) at the
/// start, every `every`-th step, the last, and every located event (with `every = 0`, the first
/// and last rows only).
pub struct EnergyWriter<S: Sink> {
    ledger: EnergyLedger,
    rows: Option<Rows<S>>,
    every: u64,
    t_end: f64,
}

impl<S: Sink> EnergyWriter<S> {
    /// The ledger's account, recorded into `sink` if given.
    #[must_use]
    pub fn new(ledger: EnergyLedger, sink: Option<S>, every: u64) -> Self {
        Self {
            ledger,
            rows: sink.map(Rows::new),
            every,
            t_end: f64::INFINITY,
        }
    }

    /// The account.
    #[must_use]
    pub fn ledger(&self) -> &EnergyLedger {
        &self.ledger
    }

    /// Evaluates the ledger's balance at the state a run ended on ([`EnergyLedger::settle`]).
    pub fn settle(&mut self, system: &Drivetrain, state: &State<'_>) {
        self.ledger.settle(system, state);
    }

    /// Continues an energy account of which an earlier part of the run wrote `rows` rows, as
    /// [`HistoryWriter::resume`] does.
    pub fn resume(&mut self, t_end: f64, rows: u64, header: bool) -> ControlFlow<()> {
        self.t_end = t_end;
        let Some(r) = self.rows.as_mut() else {
            return ControlFlow::Continue(());
        };
        r.rows = rows;
        if header {
            r.header(&energy_names())?;
        }
        ControlFlow::Continue(())
    }

    /// Rows written so far.
    #[must_use]
    pub fn written(&self) -> u64 {
        self.rows.as_ref().map_or(0, |r| r.rows)
    }

    /// Flushes the sink, so that every row written so far is in it.
    ///
    /// # Errors
    /// The first write error of the run, or the flush's.
    pub fn flush(&mut self) -> io::Result<()> {
        self.rows.as_mut().map_or(Ok(()), Rows::flush)
    }

    /// Flushes the sink; returns the ledger and the first write error of the run, or the
    /// flush's.
    pub fn finish(self) -> (EnergyLedger, io::Result<()>) {
        let flushed = self.rows.map_or(Ok(()), |r| r.finish().map(drop));
        (self.ledger, flushed)
    }

    fn row(&mut self) -> ControlFlow<()> {
        let Some(r) = self.rows.as_mut() else {
            return ControlFlow::Continue(());
        };
        let e = self.ledger.energy();
        r.values.clear();
        r.values.extend([
            e.kinetic,
            e.elastic,
            e.dissipated,
            e.external_work,
            e.residual,
        ]);
        r.write(e.t, &[])
    }
}

impl<S: Sink> Observer<Drivetrain> for EnergyWriter<S> {
    fn initial(&mut self, system: &Drivetrain, run: &Run, state: &State<'_>) -> ControlFlow<()> {
        self.t_end = run.t_end;
        self.ledger.initial(system, run, state)?;
        if let Some(r) = self.rows.as_mut() {
            r.header(&energy_names())?;
        }
        self.row()
    }

    fn substep(&mut self, system: &Drivetrain, step: &Substep<'_>) {
        self.ledger.substep(system, step);
    }

    fn step(&mut self, system: &Drivetrain, step: u64, state: &State<'_>) -> ControlFlow<()> {
        if self.rows.is_some()
            && (wanted(self.every, self.t_end, step, state.t) || state.t >= self.t_end)
        {
            self.ledger.observe(system, state)?;
            return self.row();
        }
        self.ledger.step(system, step, state)
    }

    fn event(&mut self, system: &Drivetrain, event: &Event, state: &State<'_>) -> ControlFlow<()> {
        self.ledger.event(system, event, state)?;
        self.row()
    }
}
