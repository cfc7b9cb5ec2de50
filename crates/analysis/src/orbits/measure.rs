//! The response over an orbit, measured as `clunk frf` measures a settled one: the same run
//! from the orbit's start on the same grid, so that the two compare point for point.

use drivetrain::Valid;

use super::{Orbit, Point, Shooting};
use crate::Failure;
use crate::frf::{self, Direction, Section, Start};

/// The point of `orbit`: its regime, the DOFs' and meshes' responses over one orbit period.
pub(super) fn point(
    model: &Valid,
    source: &str,
    shooting: &Shooting,
    orbit: &Orbit,
    grid: bool,
) -> Result<Point, Failure> {
    let periods = shooting.periods.max(1);
    let spec = frf::Spec {
        load: shooting.load,
        frequencies: vec![orbit.frequency_hz],
        directions: vec![Direction::Up],
        // The orbit repeats to the shooting's tolerance: its first return is periodic.
        tol: 1e-6,
        max_periods: 2 * periods,
        min_steps: shooting.min_steps,
    };
    let section = Section {
        u: orbit.u.clone(),
        v: orbit.v.clone(),
    };
    let (p, _) = frf::settle(
        model,
        source,
        &spec,
        Direction::Up,
        orbit.frequency_hz,
        Start::At(Some(&section)),
    )?;
    Ok(Point {
        orbit: orbit.clone(),
        grid,
        bifurcation: None,
        bifurcation_hz: None,
        regime: p.regime,
        dofs: p.dofs,
        meshes: p.meshes,
    })
}
