//! Invariants of assembled drivetrains on random models: contact symmetry under negation,
//! renaming and reordering, swapped meshes; energy that damping can only take away; and the
//! energy ledger against the scheme's exact energy identity.

use std::ops::ControlFlow;

use drivetrain::{Drivetrain, EnergyLedger, Model, Outputs, RunError, Simulation};
use integrator::{Event, History, Observer, Run as RunInfo, Side, State, Substep};
use proptest::prelude::*;
use serde_json::{Value, json};

/// Cases per property: 256, or `PROPTEST_CASES` for a longer run
/// (`PROPTEST_CASES=4096 cargo test --release -p drivetrain --test properties`).
fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(256)
}

#[derive(Clone, Debug)]
enum Load {
    Constant(f64),
    Harmonic {
        amplitude: f64,
        omega: f64,
        phase: f64,
    },
    /// A step to `v1` at 0 and to `v2` at `t`.
    Steps {
        t: f64,
        v1: f64,
        v2: f64,
    },
    /// Piecewise linear through `(0, v0)`, `(t, v1)` and `(0.2, v2)`.
    Table {
        t: f64,
        v: [f64; 3],
    },
}

impl Load {
    /// The signal as the model file writes it.
    fn json(&self) -> Value {
        match *self {
            Load::Constant(value) => json!({"kind": "constant", "value": value}),
            Load::Harmonic {
                amplitude,
                omega,
                phase,
            } => json!({"kind": "harmonic", "amplitude": amplitude, "omega": omega,
                "phase": phase}),
            Load::Steps { t, v1, v2 } => {
                json!({"kind": "steps", "times": [0.0, t], "values": [v1, v2]})
            }
            Load::Table { t, v } => {
                json!({"kind": "table", "times": [0.0, t, 0.2], "values": v})
            }
        }
    }
}

/// How a random model is integrated: each scheme of the family, with events located or not,
/// at fixed or adaptive steps.
#[derive(Clone, Debug)]
struct Solver {
    scheme: Value,
    locate: bool,
    adaptive: Option<f64>,
}

impl Solver {
    /// Average acceleration on the fixed grid with located events: the scheme whose energy
    /// identity the energy properties rest on.
    fn exact_energy() -> Self {
        Self {
            scheme: json!({"scheme": "average_acceleration"}),
            locate: true,
            adaptive: None,
        }
    }

    /// How closely two runs of the same equations summed in another order agree, relative to
    /// the motion's size: round-off grown over the run's 2000 grid steps on the grid; adaptive
    /// steps also follow the rounding of their error estimate (step sizes differing in the last
    /// bits change the discretization error by as much), to 1e-9.
    fn round_off(&self) -> f64 {
        if self.adaptive.is_some() { 1e-9 } else { 1e-12 }
    }

    fn json(&self) -> Value {
        let mut solver = json!({"t_end": 0.2, "dt": 1e-4, "tol": 1e-12,
            "locate_events": self.locate});
        for (k, v) in self.scheme.as_object().unwrap() {
            solver[k] = v.clone();
        }
        if let Some(tol) = self.adaptive {
            solver["adaptive"] = json!({"tol": tol, "dt_min": 1e-9, "dt_max": 2e-3});
        }
        solver
    }
}

fn solver() -> impl Strategy<Value = Solver> {
    let scheme = prop_oneof![
        Just(json!({"scheme": "average_acceleration"})),
        Just(json!({"scheme": "linear_acceleration"})),
        (0.0..1.0f64).prop_map(|rho| json!({"scheme": "generalized_alpha", "rho_inf": rho})),
        (-1.0 / 3.0..0.0f64).prop_map(|a| json!({"scheme": "hht", "hht_alpha": a})),
    ];
    (
        scheme,
        any::<bool>(),
        prop_oneof![Just(None), (1e-7..1e-4f64).prop_map(Some)],
    )
        .prop_map(|(scheme, locate, adaptive)| {
            // The error estimate vanishes for beta = 1/6: linear acceleration runs on the grid.
            let linear = scheme["scheme"] == "linear_acceleration";
            Solver {
                scheme,
                locate,
                adaptive: adaptive.filter(|_| !linear),
            }
        })
}

#[derive(Clone, Debug)]
struct Spring {
    from: usize,
    to: Option<usize>,
    k: f64,
    c: f64,
    cubic: f64,
}

#[derive(Clone, Debug)]
struct Mesh {
    driver: usize,
    driven: usize,
    r1: f64,
    r2: f64,
    k: f64,
    c: f64,
    backlash: f64,
    alpha: f64,
    /// The `no_tension` contact law instead of the gated one.
    no_tension: bool,
}

/// A two-stage clutch damper (its coast side the mirror) with hysteresis `h` (none at 0).
#[derive(Clone, Debug)]
struct Clutch {
    from: usize,
    to: Option<usize>,
    k: [f64; 2],
    until: f64,
    h: f64,
}

/// Coulomb friction of level `f` with viscous drag `c`.
#[derive(Clone, Debug)]
struct Friction {
    from: usize,
    to: Option<usize>,
    f: f64,
    c: f64,
}

/// A random drivetrain, rendered to a model file with [`Spec::model`].
#[derive(Clone, Debug)]
struct Spec {
    inertia: Vec<f64>,
    springs: Vec<Spring>,
    meshes: Vec<Mesh>,
    clutches: Vec<Clutch>,
    frictions: Vec<Friction>,
    loads: Vec<(usize, Load)>,
    initial: Vec<(f64, f64)>,
    solver: Solver,
}

impl Spec {
    /// The model file; `order` lists the DOFs in file order, the element lists are written
    /// reversed when `reverse`, and every name starts with `prefix`.
    fn model(&self, order: &[usize], reverse: bool, prefix: &str) -> Model {
        let name = |i: usize| format!("{prefix}d{i}");
        let node = |i: Option<usize>| i.map_or_else(|| "ground".to_owned(), name);
        let mut springs: Vec<Value> = self
            .springs
            .iter()
            .enumerate()
            .map(|(i, s)| {
                json!({"name": format!("{prefix}s{i}"), "from": name(s.from), "to": node(s.to),
                    "stiffness": s.k, "damping": s.c, "cubic": s.cubic})
            })
            .collect();
        let mut meshes: Vec<Value> = self
            .meshes
            .iter()
            .enumerate()
            .map(|(i, m)| {
                let law = if m.no_tension { "no_tension" } else { "gated" };
                json!({"name": format!("{prefix}m{i}"), "driver": name(m.driver), "driven": name(m.driven),
                    "driver_radius": m.r1, "driven_radius": m.r2, "stiffness": m.k,
                    "damping": m.c, "backlash": m.backlash, "alpha": m.alpha,
                    "contact_law": law})
            })
            .collect();
        let mut clutches: Vec<Value> = self
            .clutches
            .iter()
            .enumerate()
            .map(|(i, c)| {
                json!({"name": format!("{prefix}c{i}"), "from": name(c.from), "to": node(c.to),
                    "stages": [{"stiffness": c.k[0], "until": c.until}, {"stiffness": c.k[1]}],
                    "hysteresis": c.h})
            })
            .collect();
        let mut frictions: Vec<Value> = self
            .frictions
            .iter()
            .enumerate()
            .map(|(i, f)| {
                json!({"name": format!("{prefix}f{i}"), "from": name(f.from), "to": node(f.to),
                    "torque": f.f, "viscous": f.c})
            })
            .collect();
        let mut loads: Vec<Value> = self
            .loads
            .iter()
            .map(|(dof, l)| json!({"dof": name(*dof), "signal": l.json()}))
            .collect();
        if reverse {
            springs.reverse();
            meshes.reverse();
            clutches.reverse();
            frictions.reverse();
            loads.reverse();
        }
        let dofs: Vec<Value> = order
            .iter()
            .map(|&i| json!({"name": name(i), "inertia": self.inertia[i]}))
            .collect();
        let initial: Vec<Value> = order
            .iter()
            .map(|&i| json!({"dof": name(i), "u": self.initial[i].0, "v": self.initial[i].1}))
            .collect();
        let text = json!({
            "name": "random", "dofs": dofs, "springs": springs, "meshes": meshes,
            "clutches": clutches, "frictions": frictions, "loads": loads, "initial": initial, "solver": self.solver.json(),
            "output": {"every": 0}
        })
        .to_string();
        Model::from_json(&text, "random").unwrap_or_else(|e| panic!("{e}"))
    }

    fn in_order(&self) -> Model {
        self.model(&(0..self.inertia.len()).collect::<Vec<_>>(), false, "")
    }

    fn negated(&self) -> Self {
        let mut s = self.clone();
        for (_, l) in &mut s.loads {
            *l = match *l {
                Load::Constant(v) => Load::Constant(-v),
                Load::Harmonic {
                    amplitude,
                    omega,
                    phase,
                } => Load::Harmonic {
                    amplitude: -amplitude,
                    omega,
                    phase,
                },
                Load::Steps { t, v1, v2 } => Load::Steps {
                    t,
                    v1: -v1,
                    v2: -v2,
                },
                Load::Table { t, v } => Load::Table {
                    t,
                    v: v.map(|x| -x),
                },
            };
        }
        for x in &mut s.initial {
            *x = (-x.0, -x.1);
        }
        s
    }

    fn swapped(&self) -> Self {
        let mut s = self.clone();
        for m in &mut s.meshes {
            std::mem::swap(&mut m.driver, &mut m.driven);
            std::mem::swap(&mut m.r1, &mut m.r2);
        }
        s
    }
}

fn load() -> impl Strategy<Value = Load> {
    prop_oneof![
        (-1.0..1.0f64).prop_map(Load::Constant),
        (-1.0..1.0f64, 5.0..200.0f64, 0.0..6.3f64).prop_map(|(amplitude, omega, phase)| {
            Load::Harmonic {
                amplitude,
                omega,
                phase,
            }
        }),
        (0.01..0.19f64, -1.0..1.0f64, -1.0..1.0f64).prop_map(|(t, v1, v2)| Load::Steps {
            t,
            v1,
            v2
        }),
        (0.01..0.19f64, prop::array::uniform3(-1.0..1.0f64))
            .prop_map(|(t, v)| Load::Table { t, v }),
    ]
}

/// A mesh between two distinct of `n` DOFs, damped or not, with or without backlash.
fn mesh(n: usize, damped: bool, c_lo: f64) -> impl Strategy<Value = Mesh> {
    (
        0..n,
        1..n,
        0.02..0.1f64,
        0.02..0.1f64,
        1e4..1e6f64,
        c_lo * 100.0..20.0f64,
        prop_oneof![Just(0.0), 1e-4..2e-3f64],
        prop_oneof![Just(0.0), 0.0..1.0f64],
        any::<bool>(),
    )
        .prop_map(
            move |(driver, shift, r1, r2, k, c, backlash, alpha, no_tension)| Mesh {
                driver,
                driven: (driver + shift) % n,
                r1,
                r2,
                k,
                c: if damped { c } else { 0.0 },
                backlash,
                alpha,
                no_tension,
            },
        )
}

/// A two-stage clutch damper from one of `n` DOFs to another or to ground, with or without
/// hysteresis.
fn clutch(n: usize) -> impl Strategy<Value = Clutch> {
    (
        0..n,
        0..=n,
        1.0..50.0f64,
        2.0..10.0f64,
        1e-3..1e-2f64,
        prop_oneof![Just(0.0), 0.01..0.3f64],
    )
        .prop_map(move |(from, to, k, ratio, until, h)| Clutch {
            from,
            to: (to != n && to != from).then_some(to),
            k: [k, k * ratio],
            until,
            h,
        })
}

/// Random drivetrains of 2 to 4 DOFs; `damped` gives every element some damping, `cubic`
/// allows cubic springs (stiffening and softening), `loaded` adds loads, `any_solver` draws the
/// scheme, event location and adaptive steps ([`solver`]) instead of [`Solver::exact_energy`].
fn spec(damped: bool, cubic: bool, loaded: bool, any_solver: bool) -> impl Strategy<Value = Spec> {
    let c_lo = if damped { 0.01 } else { 0.0 };
    (2usize..=4)
        .prop_flat_map(move |n| {
            let spring = (0..n, 0..=n, 1.0..50.0f64, c_lo..0.3f64, -1e3..1e3f64).prop_map(
                move |(from, to, k, c, cu)| Spring {
                    from,
                    // `n` or the DOF itself is ground.
                    to: (to != n && to != from).then_some(to),
                    k,
                    c: if damped { c } else { 0.0 },
                    cubic: if cubic { cu } else { 0.0 },
                },
            );
            let mesh = mesh(n, damped, c_lo);
            let clutch = clutch(n);
            let friction =
                (0..n, 0..=n, 0.05..0.5f64, c_lo..0.3f64).prop_map(move |(from, to, f, c)| {
                    Friction {
                        from,
                        to: (to != n && to != from).then_some(to),
                        f,
                        c: if damped { c } else { 0.0 },
                    }
                });
            (
                prop::collection::vec(0.05..1.0f64, n),
                prop::collection::vec(spring, 1..=n),
                prop::collection::vec(mesh, 1..=2),
                prop::collection::vec(clutch, 0..=1),
                prop::collection::vec(friction, 0..=1),
                prop::collection::vec((0..n, load()), if loaded { 1..=2 } else { 0..=0 }),
                prop::collection::vec((-1e-2..1e-2f64, -0.5..0.5f64), n),
                if any_solver {
                    solver().boxed()
                } else {
                    Just(Solver::exact_energy()).boxed()
                },
            )
        })
        .prop_map(
            |(inertia, springs, meshes, mut clutches, mut frictions, loads, initial, solver)| {
                // Without event location a slider's stick and slip are decided at step ends on
                // a bond far stiffer than the rest, where round-off picks the branch: no
                // property holds to round-off there, so sliders come with located runs only.
                if !solver.locate {
                    clutches.retain(|c| c.h == 0.0);
                    frictions.clear();
                }
                Spec {
                    inertia,
                    springs,
                    meshes,
                    clutches,
                    frictions,
                    loads,
                    initial,
                    solver,
                }
            },
        )
}

/// The run's grid points and, per point, every mesh's (delta, contact, force).
struct Run {
    history: History,
    meshes: Vec<Vec<(f64, i8, f64)>>,
    dofs: Vec<String>,
    mesh_names: Vec<String>,
}

/// The run, or `None` when the drivetrain itself runs away (a softening cubic spring driven
/// past the peak of its force, whose stiffness then turns negative).
fn run(model: &Model) -> Option<Run> {
    let mut sim = Simulation::new(model.clone()).expect("valid model");
    let mut history = History::new();
    match sim.run(Outputs::default(), &mut history).result {
        Ok(()) => {}
        Err(RunError::Unstable { .. }) => return None,
        Err(e) => panic!("{e}"),
    }
    let system = sim.system();
    let meshes = (0..history.t.len())
        .map(|k| {
            let state = history.state(k);
            (0..system.mesh_names().len())
                .map(|m| {
                    let r = system.mesh(m, &state);
                    (r.delta, r.contact.as_i8(), r.force)
                })
                .collect()
        })
        .collect();
    Some(Run {
        history,
        meshes,
        dofs: system.dof_names().to_vec(),
        mesh_names: system.mesh_names().to_vec(),
    })
}

/// The runs of a model and of a variant that must behave as it does: skipped (the case
/// assumed away) when the model runs away, and then the variant must run away too.
fn pair(model: &Model, variant: &Model) -> Result<(Run, Run), TestCaseError> {
    let (a, b) = (run(model), run(variant));
    prop_assert_eq!(
        a.is_some(),
        b.is_some(),
        "one of the two runs away, not the other"
    );
    prop_assume!(a.is_some(), "the drivetrain runs away");
    Ok((a.unwrap(), b.unwrap()))
}

fn scale(x: &[f64]) -> f64 {
    x.iter().fold(f64::MIN_POSITIVE, |m, v| m.max(v.abs()))
}

/// `|a - sign b| <= tol max|a|`, elementwise.
fn close(a: &[f64], b: &[f64], sign: f64, tol: f64) -> Result<(), TestCaseError> {
    prop_assert_eq!(a.len(), b.len());
    let s = scale(a);
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        prop_assert!(
            (x - sign * y).abs() <= tol * s,
            "entry {}: {} against {}",
            i,
            x,
            sign * y
        );
    }
    Ok(())
}

/// A model's DOF `i` in a run whose DOFs are in another order: the column of each value.
fn by_name(run: &Run, data: &[f64], names: &[String]) -> Vec<f64> {
    let n = run.dofs.len();
    let cols: Vec<usize> = names
        .iter()
        .map(|d| run.dofs.iter().position(|x| x == d).unwrap())
        .collect();
    data.chunks_exact(n)
        .flat_map(|row| cols.iter().map(move |&c| row[c]))
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    /// Eq. 9 is odd and its classifier mirror-symmetric, so negating every load and the
    /// initial state negates the whole response: u, v, a, delta, the contact state and the
    /// mesh force, at every point. Exactly: IEEE negation commutes with every rounding, the
    /// flanks' event functions swap exactly, and the contact regimes' matrices are the same.
    #[test]
    fn negating_loads_and_initial_state_negates_the_response(s in spec(true, true, true, true)) {
        let (a, b) = pair(&s.in_order(), &s.negated().in_order())?;
        prop_assert_eq!(&a.history.t, &b.history.t);
        let negated = |x: &[f64]| x.iter().map(|v| -v).collect::<Vec<f64>>();
        prop_assert_eq!(&a.history.u, &negated(&b.history.u));
        prop_assert_eq!(&a.history.v, &negated(&b.history.v));
        prop_assert_eq!(&a.history.a, &negated(&b.history.a));
        for (ma, mb) in a.meshes.iter().zip(&b.meshes) {
            for (x, y) in ma.iter().zip(mb) {
                prop_assert_eq!((x.0, x.1, x.2), (-y.0, -y.1, -y.2));
            }
        }
    }

    /// The names and the order of DOFs, springs, meshes and loads in the file are only labels
    /// and the order of the columns: the response of each DOF and mesh is the same, to
    /// round-off (sums taken in another order).
    #[test]
    fn renaming_and_reordering_the_file_changes_nothing_but_the_columns(
        s in spec(true, true, true, true),
        seed in any::<u64>(),
    ) {
        // Adaptive steps without event location cross kinks inside steps, where the error
        // estimate jumps with the state: a rounding-level difference can flip one step's
        // acceptance and the two runs then take different step sequences, each correct.
        prop_assume!(s.solver.locate || s.solver.adaptive.is_none());
        let n = s.inertia.len();
        let mut order: Vec<usize> = (0..n).collect();
        // A permutation from the seed (Fisher-Yates on a small LCG).
        let mut x = seed;
        for i in (1..n).rev() {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            order.swap(i, (x >> 33) as usize % (i + 1));
        }
        let (a, b) = pair(&s.in_order(), &s.model(&order, true, "gear-"))?;
        // Adaptive steps follow the rounding of their error estimate ([`Solver::round_off`]).
        close(&a.history.t, &b.history.t, 1.0, s.solver.round_off())?;
        let names: Vec<String> = a.dofs.iter().map(|d| format!("gear-{d}")).collect();
        close(&a.history.u, &by_name(&b, &b.history.u, &names), 1.0, 1e-9)?;
        close(&a.history.v, &by_name(&b, &b.history.v, &names), 1.0, 1e-9)?;
        let u_max = scale(&a.history.u);
        for (m, mesh) in a.mesh_names.iter().enumerate() {
            let mb = b.mesh_names.iter().position(|x| *x == format!("gear-{mesh}")).unwrap();
            // delta = r1 u1 - r2 u2 from angles that agree to 1e-9 of the largest.
            let d_tol = 2e-9 * (s.meshes[m].r1 + s.meshes[m].r2) * u_max;
            for (ra, rb) in a.meshes.iter().zip(&b.meshes) {
                prop_assert_eq!(ra[m].1, rb[mb].1, "mesh {} contact", mesh);
                prop_assert!((ra[m].0 - rb[mb].0).abs() <= d_tol);
            }
        }
    }

    /// Swapping a mesh's driver and driven, with their radii, negates its delta, contact state
    /// and force and leaves the motion unchanged. The two runs round differently (the
    /// tangent's `k r1 r2` against `k r2 r1`), to [`Solver::round_off`] of the motion:
    /// `delta = r1 u1 - r2 u2` then differs by at most that times `(r1 + r2) max|u|`, `delta'`
    /// by that times `(r1 + r2) max|v|`,
    /// and the force `k f(delta) + c delta'` by `k` and `c` times those.
    #[test]
    fn swapping_driver_and_driven_mirrors_the_mesh(s in spec(true, true, true, true)) {
        let (a, b) = pair(&s.in_order(), &s.swapped().in_order())?;
        let tol = s.solver.round_off();
        close(&a.history.u, &b.history.u, 1.0, tol)?;
        close(&a.history.v, &b.history.v, 1.0, tol)?;
        let (u_max, v_max) = (scale(&a.history.u), scale(&a.history.v));
        for (k, (ma, mb)) in a.meshes.iter().zip(&b.meshes).enumerate() {
            for ((x, y), mesh) in ma.iter().zip(mb).zip(&s.meshes) {
                let r = mesh.r1 + mesh.r2;
                let (d_tol, rate_tol) = (2.0 * tol * r * u_max, 2.0 * tol * r * v_max);
                prop_assert_eq!(x.1, -y.1);
                prop_assert!((x.0 + y.0).abs() <= d_tol, "point {}: delta {} against {}", k, x.0, y.0);
                prop_assert!(
                    (x.2 + y.2).abs() <= mesh.k * d_tol + mesh.c * rate_tol,
                    "point {}: force {} against {}", k, x.2, y.2
                );
            }
        }
    }

    /// Without loads, average acceleration with located contact changes integrates each
    /// regime's linear law exactly in the energy sense, so `E_kin + E_el` can only fall:
    /// by `dt v_bar^T C v_bar >= 0` a step (Geradin & Rixen sec. 7.3.4), up to the Newton
    /// tolerance and round-off.
    #[test]
    fn damped_unloaded_energy_never_increases(s in spec(true, false, false, false)) {
        let model = s.in_order();
        let mut sim = Simulation::new(model).unwrap();
        let mut history = History::new();
        sim.run(Outputs::default(), &mut history).result.unwrap();
        let system = sim.system();
        let energy: Vec<f64> = (0..history.len())
            .map(|k| {
                let state = history.state(k);
                system.kinetic_energy(state.v) + system.elastic_energy(&state)
            })
            .collect();
        let e0 = energy[0];
        for (k, w) in energy.windows(2).enumerate() {
            prop_assert!(w[1] <= w[0] + 1e-12 * e0, "step {}: {} -> {}", k, w[0], w[1]);
        }
    }

    /// The ledger's residual is exactly the trapezoidal rule's error on the cubic springs,
    /// `sum -cubic (x_{n+1} - x_n)^3 (x_n + x_{n+1}) / 4` over every integrator step: the
    /// linear parts balance exactly for average acceleration with located events. What is
    /// left is the Newton tolerance, `tol |du|_1 (|F| + |M a|)` per step, and round-off.
    #[test]
    fn the_ledger_residual_is_the_cubic_quadrature_error(s in spec(true, true, true, false)) {
        // A no-tension flank lets go with its spring still compressed, and that energy leaves
        // with the contact: the gated law alone balances exactly.
        let mut s = s;
        for m in &mut s.meshes {
            m.no_tension = false;
        }
        let model = s.in_order();
        let tol = model.solver.tol;
        let mut sim = Simulation::new(model).unwrap();
        let mut check = Check {
            ledger: EnergyLedger::new(),
            springs: s.springs.clone(),
            inertia: s.inertia.clone(),
            tol,
            u: Vec::new(),
            predicted: 0.0,
            allowance: 0.0,
            energy_scale: 0.0,
            worst: 0.0,
        };
        let result = sim.run(Outputs::default(), &mut check).result;
        // A softening spring driven past the peak of its force runs away for real.
        prop_assume!(!matches!(result, Err(RunError::Unstable { .. })), "the drivetrain runs away");
        result.unwrap();
        prop_assert!(check.worst <= 1.0, "residual off its prediction by {} of the allowance", check.worst);
    }
}

/// Keeps the energy ledger and checks its residual, at every grid point, against the
/// predicted cubic quadrature error.
struct Check {
    ledger: EnergyLedger,
    springs: Vec<Spring>,
    inertia: Vec<f64>,
    tol: f64,
    u: Vec<f64>,
    predicted: f64,
    allowance: f64,
    energy_scale: f64,
    worst: f64,
}

impl Observer<Drivetrain> for Check {
    fn initial(
        &mut self,
        system: &Drivetrain,
        run: &RunInfo,
        state: &State<'_>,
    ) -> ControlFlow<()> {
        self.u = state.u.to_vec();
        self.ledger.initial(system, run, state)
    }

    fn event(&mut self, system: &Drivetrain, event: &Event, state: &State<'_>) -> ControlFlow<()> {
        self.ledger.event(system, event, state)
    }

    fn substep(&mut self, system: &Drivetrain, step: &Substep<'_>) {
        self.ledger.substep(system, step);
        let end = &step.end;
        let x = |u: &[f64], s: &Spring| u[s.from] - s.to.map_or(0.0, |j| u[j]);
        for sp in &self.springs {
            let (x0, x1) = (x(&self.u, sp), x(end.u, sp));
            self.predicted -= sp.cubic * (x1 - x0).powi(3) * (x0 + x1) / 4.0;
        }
        let du: f64 = end.u.iter().zip(&self.u).map(|(a, b)| (a - b).abs()).sum();
        let mut f = vec![0.0; end.u.len()];
        integrator::Residual::external_force(system, end.t, Side::After, &mut f);
        let ma = end
            .a
            .iter()
            .zip(&self.inertia)
            .fold(0.0f64, |m, (a, j)| m.max((a * j).abs()));
        let fmax = f.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        self.allowance += 2.0 * self.tol * du * (fmax + ma);
        self.u.copy_from_slice(end.u);
        let energy = system.kinetic_energy(end.v) + system.elastic_energy(end).abs();
        self.energy_scale = self.energy_scale.max(energy);
    }

    fn step(&mut self, system: &Drivetrain, _k: u64, state: &State<'_>) -> ControlFlow<()> {
        // The balance at every grid point, not only at the ledger's own decimated ones.
        let _ = self.ledger.observe(system, state);
        // Round-off: a few ulps of the energy scale per step, accumulated.
        let roundoff = 1e-12 * self.energy_scale.max(f64::MIN_POSITIVE);
        let off = (self.ledger.energy().residual - self.predicted).abs();
        self.worst = self.worst.max(off / (self.allowance + roundoff));
        ControlFlow::Continue(())
    }
}

/// A chain of `n` inertias (`drivetrain::examples::chain`) with each mesh's backlash and
/// stiffness drawn, integrated by the sparse path (it declares its pattern and has at least 64
/// DOFs) and, with the pattern hidden, by the dense one, on the same equations and steps.
fn sparse_and_dense(
    n: usize,
    backlash: &[f64],
    stiffness: f64,
    solver: &Solver,
) -> (History, History, u64, u64) {
    let mut model = drivetrain::examples::chain(n, 1e-4, 0.05);
    for (m, b) in model.meshes.iter_mut().zip(backlash.iter().cycle()) {
        m.backlash = *b;
        m.stiffness = stiffness;
    }
    let mut doc = serde_json::to_value(&model).unwrap();
    let mut settings = solver.json();
    settings["t_end"] = json!(0.05);
    settings["max_steps"] = json!(1e12);
    doc["solver"] = settings;
    let model = Model::from_json(&doc.to_string(), "chain").unwrap();
    let mut sparse = Simulation::new(model.clone()).unwrap();
    assert!(sparse.stepper().is_sparse());
    let mut a = History::new();
    sparse.integrate(&mut a).unwrap();
    let mut system = Drivetrain::new(&model).unwrap();
    system.declare_pattern(false);
    let (u0, v0) = model.initial_state(&model.dof_map());
    let s = &model.solver;
    let mut dense =
        integrator::Stepper::new(system, s.newmark(), s.newton(), 0.0, &u0, &v0).unwrap();
    assert!(!dense.is_sparse());
    dense.set_events(s.events()).unwrap();
    let mut b = History::new();
    match (s.adaptive, sparse.grid()) {
        (Some(opts), _) => dense.run_adaptive(s.t_end, s.dt, &opts.into(), &mut b),
        (None, Some(grid)) => dense.run(&grid, &mut b),
        (None, None) => unreachable!("a fixed-step run has a grid"),
    }
    .unwrap();
    (a, b, sparse.stats().events, dense.stats().events)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    /// The sparse path (fill-reducing ordering, `L D L^T`) and the dense LU integrate the same
    /// equations to round-off at every point, with the same events: random chains of 64 to 96
    /// DOFs, each mesh with its own clearance (none to 0.2 mm) and a stiffness over two
    /// decades, under every scheme, located or not, on the grid or adaptive. The two solvers
    /// round differently (other orderings, other pivots); the tolerance is that of the
    /// swapped-mesh property ([`Solver::round_off`]) times 100 for the conditioning of the
    /// stiff meshes against the soft shafts (`1e7 / 1e3` at most 1e4, of which the solves lose
    /// the square root).
    #[test]
    fn the_sparse_path_integrates_as_the_dense_one(
        n in 64usize..=96,
        backlash in prop::collection::vec(prop_oneof![Just(0.0), 1e-6..2e-4f64], 1..=4),
        stiffness in 1e6..1e8f64,
        solver in solver(),
    ) {
        let (a, b, events_a, events_b) = sparse_and_dense(n, &backlash, stiffness, &solver);
        let tol = 100.0 * solver.round_off();
        prop_assert_eq!(events_a, events_b);
        close(&a.t, &b.t, 1.0, tol)?;
        close(&a.u, &b.u, 1.0, tol)?;
        close(&a.v, &b.v, 1.0, tol)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases() / 4))]

    /// A run resumed from a checkpoint taken at a random point ends as the uninterrupted run,
    /// to the bit: the rows after the checkpoint, the state with its regime and history, the
    /// counters, the impact report and the energy account. Random drivetrains with every
    /// element kind, under every scheme, located or not, on the grid or adaptive.
    #[test]
    fn a_run_resumed_from_any_point_ends_as_the_uninterrupted_one(
        s in spec(true, true, true, true),
        split in 0.02..0.98f64,
    ) {
        let model = s.in_order();
        let mut whole = Simulation::new(model.clone()).expect("valid model");
        let mut all = drivetrain::Columns::new();
        let out = whole.run(Outputs { history: Some(&mut all), ..Outputs::default() }, ());
        prop_assume!(!matches!(out.result, Err(RunError::Unstable { .. })), "runs away");
        prop_assert!(out.result.is_ok(), "{:?}", out.result);
        let mut first = None;
        let mut save = |c: &drivetrain::Checkpoint| {
            first.get_or_insert_with(|| c.to_bytes());
            Ok(())
        };
        let mut checkpointed = Simulation::new(model.clone()).expect("valid model");
        let every = split * model.solver.t_end;
        let checkpoints = drivetrain::Checkpoints { every, save: &mut save };
        checkpointed.run_with(Outputs::default(), (), Some(checkpoints)).result.unwrap();
        let Some(bytes) = first else {
            // The run's last step reached past the split: nothing to resume.
            return Ok(());
        };
        let checkpoint = drivetrain::Checkpoint::from_bytes(&bytes).unwrap();
        let mut resumed = Simulation::new(model).expect("valid model");
        resumed.restore_checkpoint(&checkpoint).unwrap();
        let mut rest = drivetrain::Columns::new();
        resumed.run(Outputs { history: Some(&mut rest), ..Outputs::default() }, ()).result.unwrap();
        let from = usize::try_from(checkpoint.snapshot.written.history).unwrap();
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<u64>>();
        prop_assert_eq!(all.names(), rest.names());
        for name in all.names() {
            prop_assert_eq!(
                bits(&all.column(name).unwrap()[from..]),
                bits(rest.column(name).unwrap()),
                "column {}", name
            );
        }
        let (a, b) = (whole.state(), resumed.state());
        prop_assert_eq!(bits(a.u), bits(b.u));
        prop_assert_eq!(bits(a.v), bits(b.v));
        prop_assert_eq!(bits(a.a), bits(b.a));
        prop_assert_eq!(bits(a.history), bits(b.history));
        prop_assert_eq!(a.regime, b.regime);
        prop_assert_eq!(whole.stats(), resumed.stats());
        prop_assert_eq!(whole.report(), resumed.report());
        prop_assert_eq!(whole.energy(), resumed.energy());
    }
}
