//! Fuzzing of model parsing, validation and assembly: arbitrary JSON, and valid models with
//! random parts replaced. Nothing may panic, hang or allocate without bound; a model that
//! validates must assemble, start and step (or fail with an error value).
//!
//! `PROPTEST_CASES=100000 cargo test --release -p drivetrain --test fuzz` runs it for longer
//! (docs/reliability.md reports such a run).

use drivetrain::{Drivetrain, Model, Simulation};
use proptest::prelude::*;
use serde_json::{Map, Number, Value};

/// The model format's field names, so that random objects reach deep into the deserializer.
const KEYS: &[&str] = &[
    "name",
    "description",
    "dofs",
    "inertia",
    "springs",
    "from",
    "to",
    "stiffness",
    "damping",
    "cubic",
    "meshes",
    "driver",
    "driven",
    "driver_radius",
    "driven_radius",
    "backlash",
    "alpha",
    "loads",
    "dof",
    "signal",
    "kind",
    "value",
    "amplitude",
    "omega",
    "phase",
    "offset",
    "times",
    "values",
    "initial",
    "u",
    "v",
    "solver",
    "t_end",
    "dt",
    "scheme",
    "gamma",
    "beta",
    "rho_inf",
    "hht_alpha",
    "tol",
    "max_iter",
    "locate_events",
    "adaptive",
    "dt_min",
    "dt_max",
    "max_steps",
    "output",
    "every",
    "max_bytes",
    "ground",
    "gear_in",
    "gear_out",
    "constant",
    "harmonic",
    "steps",
    "table",
    "newmark",
    "average_acceleration",
    "linear_acceleration",
    "generalized_alpha",
    "hht",
];

fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        any::<f64>().prop_filter("finite", |x| x.is_finite()),
        -10.0..10.0f64,
        Just(0.0),
        Just(1e-300),
        Just(1e300),
        Just(-1.0),
        (0u32..30).prop_map(|e| 10f64.powi(-(e as i32))),
    ]
}

fn leaf() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        number().prop_map(|x| Number::from_f64(x).map_or(Value::Null, Value::Number)),
        any::<i64>().prop_map(|i| Value::Number(i.into())),
        any::<u64>().prop_map(|i| Value::Number(i.into())),
        prop::sample::select(KEYS).prop_map(|k| Value::String(k.to_owned())),
        "[ -~]{0,12}".prop_map(Value::String),
    ]
}

fn value() -> impl Strategy<Value = Value> {
    leaf().prop_recursive(5, 96, 8, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
            prop::collection::vec((prop::sample::select(KEYS), inner), 0..8).prop_map(|kv| {
                Value::Object(
                    kv.into_iter()
                        .map(|(k, v)| (k.to_owned(), v))
                        .collect::<Map<_, _>>(),
                )
            }),
        ]
    })
}

/// A mutation: walk down by `path` (an index per level, modulo the children there) and
/// replace what is found, remove it, or duplicate it.
#[derive(Clone, Debug)]
enum Edit {
    Replace(Vec<usize>, Value),
    /// Replace a number by another: the model stays well-typed and often valid.
    Renumber(Vec<usize>, f64),
    Remove(Vec<usize>),
    Duplicate(Vec<usize>),
}

fn edit() -> impl Strategy<Value = Edit> {
    let path = prop::collection::vec(any::<usize>(), 1..6);
    prop_oneof![
        3 => (path.clone(), value()).prop_map(|(p, v)| Edit::Replace(p, v)),
        4 => (path.clone(), number()).prop_map(|(p, x)| Edit::Renumber(p, x)),
        1 => path.clone().prop_map(Edit::Remove),
        1 => path.prop_map(Edit::Duplicate),
    ]
}

/// Applies an edit at the node `path` leads to (stopping early at a leaf).
fn apply(root: &mut Value, path: &[usize], edit: &Edit) {
    let (&first, rest) = path.split_first().expect("non-empty path");
    let go_deeper = !rest.is_empty();
    match root {
        Value::Object(map) if !map.is_empty() => {
            let key = map.keys().nth(first % map.len()).unwrap().clone();
            let child = map.get_mut(&key).unwrap();
            if go_deeper && (child.is_object() || child.is_array()) {
                return apply(child, rest, edit);
            }
            match edit {
                Edit::Replace(_, v) => *child = v.clone(),
                Edit::Renumber(_, x) => renumber(child, *x),
                Edit::Remove(_) => {
                    map.remove(&key);
                }
                Edit::Duplicate(_) => {
                    let c = child.clone();
                    map.insert(format!("{key}_copy"), c);
                }
            }
        }
        Value::Array(items) if !items.is_empty() => {
            let i = first % items.len();
            if go_deeper && (items[i].is_object() || items[i].is_array()) {
                return apply(&mut items[i], rest, edit);
            }
            match edit {
                Edit::Replace(_, v) => items[i] = v.clone(),
                Edit::Renumber(_, x) => renumber(&mut items[i], *x),
                Edit::Remove(_) => {
                    items.remove(i);
                }
                Edit::Duplicate(_) => {
                    let c = items[i].clone();
                    items.insert(i, c);
                }
            }
        }
        _ => match edit {
            Edit::Replace(_, v) => *root = v.clone(),
            Edit::Renumber(_, x) => renumber(root, *x),
            _ => {}
        },
    }
}

fn renumber(v: &mut Value, x: f64) {
    if v.is_number()
        && let Some(n) = Number::from_f64(x)
    {
        *v = Value::Number(n);
    }
}

fn fixture(name: &str) -> Value {
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(format!("{name}.json"));
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Parses, validates, and when valid assembles, starts and steps the model a little.
fn exercise(text: &str) -> Result<(), TestCaseError> {
    let Ok(model) = Model::from_json(text, "fuzz") else {
        return Ok(());
    };
    if model.validate().is_err() {
        return Ok(());
    }
    let system = Drivetrain::new(&model);
    prop_assert!(
        system.is_ok(),
        "a valid model failed to assemble: {:?}",
        system.err()
    );
    let system = system.unwrap();
    let _ = (
        model.step_estimate(),
        model.output_estimate(),
        system.max_frequency(),
    );
    if let Ok(mut sim) = Simulation::new(model.clone()) {
        let stepper = sim.stepper_mut();
        for _ in 0..50 {
            if stepper.step(model.solver.dt).is_err() {
                break;
            }
            let s = stepper.state();
            prop_assert!(s.u.iter().chain(s.v).chain(s.a).all(|x| x.is_finite()));
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn arbitrary_json_never_panics(v in value()) {
        exercise(&v.to_string())?;
    }

    #[test]
    fn valid_models_with_random_parts_replaced_never_panic(
        which in prop::sample::select(&["ip_tip", "ip_b1mm", "sdof_force2_neg", "sdof_force3_pos"][..]),
        edits in prop::collection::vec(edit(), 1..4),
    ) {
        let mut v = fixture(which);
        for e in &edits {
            let path = match e {
                Edit::Replace(p, _) | Edit::Renumber(p, _) | Edit::Remove(p) | Edit::Duplicate(p) => p,
            };
            apply(&mut v, path, e);
        }
        exercise(&v.to_string())?;
    }

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,64}", cut in any::<usize>()) {
        exercise(&text)?;
        // And every prefix of a valid model.
        let valid = fixture("ip_tip").to_string();
        let mut end = cut % valid.len();
        while !valid.is_char_boundary(end) {
            end -= 1;
        }
        exercise(&valid[..end])?;
    }
}
