//! The reference's own equations of the memoryless driveline laws, from docs/model-format.md:
//! a mesh's periodic excitations and a clutch damper's staged curve without hysteresis.

/// `sum a cos(w s + phi)` in the time (`w = 2 pi f`) or the driver's angle (`w = order z`),
/// from docs/model-format.md's periodic functions.
#[derive(Clone, Debug)]
pub(crate) struct Wave {
    in_angle: bool,
    terms: Vec<(f64, f64, f64)>,
}

impl Wave {
    pub(crate) fn of(p: &drivetrain::Periodic) -> Self {
        let terms = p
            .harmonics
            .iter()
            .map(|h| {
                let w = match (p.teeth, h.order, h.frequency) {
                    (Some(z), Some(n), _) => n * z,
                    (_, _, Some(f)) => 2.0 * std::f64::consts::PI * f,
                    _ => 0.0,
                };
                (w, h.amplitude, h.phase)
            })
            .collect();
        Self {
            in_angle: p.teeth.is_some(),
            terms,
        }
    }

    /// The value and its time derivative at `t` with the driver at `theta`, turning at `omega`.
    pub(crate) fn at(&self, t: f64, theta: f64, omega: f64) -> (f64, f64) {
        let (s, ds) = if self.in_angle {
            (theta, omega)
        } else {
            (t, 1.0)
        };
        self.terms.iter().fold((0.0, 0.0), |(e, de), (w, a, phi)| {
            let arg = w * s + phi;
            (e + a * arg.cos(), de - a * w * ds * arg.sin())
        })
    }
}

/// A clutch damper without hysteresis (`clutches[i]`): the staged curve `K(x)` and viscous
/// damping on `x = u_from - u_to`.
#[derive(Clone, Debug)]
pub(crate) struct Clutch {
    pub(crate) from: Option<usize>,
    pub(crate) to: Option<usize>,
    /// Each side's stages from the origin outwards: `(stiffness, start, end)` in angle
    /// magnitude (rad), the last one's end infinite; drive then coast.
    pub(crate) sides: [Vec<(f64, f64, f64)>; 2],
    pub(crate) c: f64,
    /// The first of its event functions: one per stage end on each side, then the origin.
    pub(crate) events: usize,
}

impl Clutch {
    /// `K(x)` and its slope, by summing each stage's share of `|x|`.
    pub(crate) fn curve(&self, x: f64) -> (f64, f64) {
        let (side, sign) = if x >= 0.0 {
            (&self.sides[0], 1.0)
        } else {
            (&self.sides[1], -1.0)
        };
        let a = x.abs();
        let mut torque = 0.0;
        let mut slope = side[0].0;
        for &(k, start, end) in side {
            if a > start {
                torque += k * (a.min(end) - start);
                slope = k;
            }
        }
        (sign * torque, slope)
    }

    pub(crate) fn event_count(&self) -> usize {
        self.sides[0].len() + self.sides[1].len() - 1
    }
}
