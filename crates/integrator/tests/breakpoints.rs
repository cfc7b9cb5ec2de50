//! Load breakpoints: every step lands on them, also after the loads change between steps.

use integrator::{At, Newmark, Newton, Residual, Side, Stepper};

/// A free unit mass under a staircase load: `u'' = F(t)`, with `F` rising by 1 at each time
/// of `steps` (its breakpoints). From rest at the origin,
/// `u(t) = sum over the steps before t of (t - T_k)^2 / 2`, which Newmark integrates exactly
/// (a constant acceleration between breakpoints) when every step lands on them.
struct Staircase {
    steps: Vec<f64>,
}

impl Staircase {
    fn exact(&self, t: f64) -> f64 {
        self.steps
            .iter()
            .filter(|&&tk| tk < t)
            .map(|tk| 0.5 * (t - tk) * (t - tk))
            .sum()
    }
}

impl Residual for Staircase {
    fn dim(&self) -> usize {
        1
    }
    fn mass_entries(&self) -> Vec<(usize, usize, f64)> {
        vec![(0, 0, 1.0)]
    }
    fn internal_force(&self, _at: &At<'_>, _u: &[f64], _v: &[f64], p: &mut [f64]) {
        p[0] = 0.0;
    }
    fn add_tangent(
        &self,
        _at: &At<'_>,
        _u: &[f64],
        _v: &[f64],
        _cu: f64,
        _cv: f64,
        _add: &mut dyn FnMut(usize, usize, f64),
    ) {
    }
    fn external_force(&self, t: f64, side: Side, f: &mut [f64]) {
        let passed = |tk: f64| tk < t || (tk == t && side == Side::After);
        f[0] = self.steps.iter().filter(|&&tk| passed(tk)).count() as f64;
    }
    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        self.steps.iter().copied().find(|&tk| tk > t)
    }
}

/// The staircase's state against its closed form, to round-off.
fn assert_exact(s: &Stepper<Staircase>) {
    let (t, u) = (s.state().t, s.state().u[0]);
    let exact = s.system().exact(t);
    assert!((u - exact).abs() < 1e-13, "t = {t}: {u} vs {exact}");
}

#[test]
fn every_breakpoint_is_landed_on_also_after_the_loads_change() {
    let staircase = Staircase {
        steps: vec![0.25, 0.55],
    };
    let mut s = Stepper::new(
        staircase,
        Newmark::default(),
        Newton::default(),
        0.0,
        &[0.0],
        &[0.0],
    )
    .unwrap();
    // Both breakpoints, each inside a step of 0.1 s: the second is asked for once the first
    // is passed.
    for _ in 0..7 {
        s.step(0.1).unwrap();
    }
    assert_exact(&s);
    // New loads between two steps: breakpoints ahead, where the stepper last heard of none.
    s.system_mut().steps.extend([0.75, 0.85]);
    s.restart().unwrap();
    for _ in 0..4 {
        s.step(0.1).unwrap();
    }
    assert_exact(&s);
}
