//! Every validation rule of the model format, each named by field path and expectation.

use drivetrain::{LoadError, Model};
use serde_json::{Value, json};

fn base() -> Value {
    json!({
        "name": "ip",
        "dofs": [{"name": "gear_in", "inertia": 0.5}, {"name": "gear_out", "inertia": 0.5}],
        "springs": [{"name": "shaft_out", "from": "gear_out", "to": "ground", "stiffness": 10.0}],
        "meshes": [{"name": "mesh", "driver": "gear_in", "driven": "gear_out",
                    "driver_radius": 0.01, "driven_radius": 0.01,
                    "stiffness": 1e8, "damping": 5e4, "backlash": 1e-3}],
        "loads": [{"dof": "gear_in", "signal": {"kind": "constant", "value": 0.45}}],
        "initial": [{"dof": "gear_in", "u": 0.0, "v": 0.0}],
        "solver": {"t_end": 5.0, "dt": 1e-4}
    })
}

/// Applies `edit` to the base model and returns the load error.
fn error_of(edit: impl FnOnce(&mut Value)) -> LoadError {
    let mut v = base();
    edit(&mut v);
    let text = v.to_string();
    match Model::from_json(&text, "test.json") {
        Err(e) => e,
        Ok(model) => match model.validate() {
            Err(issues) => LoadError::Invalid {
                source_name: "test.json".into(),
                issues,
            },
            Ok(()) => panic!("model should be invalid: {text}"),
        },
    }
}

/// Asserts the model is invalid with an issue at `path` whose expectation contains `expected`.
#[track_caller]
fn assert_issue(edit: impl FnOnce(&mut Value), path: &str, expected: &str) {
    match error_of(edit) {
        LoadError::Invalid { issues, .. } => assert!(
            issues
                .iter()
                .any(|i| i.path == path && i.expected.contains(expected)),
            "wanted {path}: {expected}; got {issues:?}"
        ),
        other => panic!("wanted a validation issue at {path}, got {other}"),
    }
}

#[track_caller]
fn assert_parse_error(edit: impl FnOnce(&mut Value), path: &str, message: &str) {
    match error_of(edit) {
        e @ LoadError::Parse { .. } => {
            let LoadError::Parse {
                path: p,
                message: m,
                ..
            } = &e
            else {
                unreachable!()
            };
            assert_eq!(p, path, "{e}");
            assert!(m.contains(message), "wanted {message:?} in {e}");
            assert!(e.to_string().starts_with("test.json: "), "{e}");
        }
        other => panic!("wanted a parse error at {path}, got {other}"),
    }
}

#[test]
fn the_base_model_is_valid() {
    Model::from_json(&base().to_string(), "test.json")
        .unwrap()
        .validate()
        .unwrap();
}

#[test]
fn names_must_be_unique_well_formed_and_not_ground() {
    assert_issue(
        |v| v["dofs"][1]["name"] = json!("gear_in"),
        "dofs[1].name",
        "unique name",
    );
    assert_issue(
        |v| v["meshes"][0]["name"] = json!("shaft_out"),
        "meshes[0].name",
        "unique name",
    );
    assert_issue(
        |v| v["dofs"][0]["name"] = json!("ground"),
        "dofs[0].name",
        "reserved",
    );
    assert_issue(
        |v| v["dofs"][0]["name"] = json!("gear in"),
        "dofs[0].name",
        "letters, digits",
    );
    assert_issue(
        |v| v["dofs"][0]["name"] = json!(""),
        "dofs[0].name",
        "letters, digits",
    );
    assert_issue(|v| v["name"] = json!(" "), "name", "non-empty");
}

#[test]
fn references_must_resolve() {
    assert_issue(
        |v| v["springs"][0]["from"] = json!("gear_x"),
        "springs[0].from",
        "one of the DOFs",
    );
    assert_issue(
        |v| v["springs"][0]["from"] = json!("ground"),
        "springs[0].to",
        "other than from",
    );
    assert_issue(
        |v| v["meshes"][0]["driven"] = json!("nowhere"),
        "meshes[0].driven",
        "one of the DOFs",
    );
    assert_issue(
        |v| v["meshes"][0]["driven"] = json!("ground"),
        "meshes[0].driven",
        "not ground",
    );
    assert_issue(
        |v| v["meshes"][0]["driven"] = json!("gear_in"),
        "meshes[0].driven",
        "other than driver",
    );
    assert_issue(
        |v| v["loads"][0]["dof"] = json!("x"),
        "loads[0].dof",
        "one of the DOFs",
    );
    assert_issue(
        |v| v["initial"][0]["dof"] = json!("x"),
        "initial[0].dof",
        "one of the DOFs",
    );
    assert_issue(
        |v| v["initial"] = json!([{"dof": "gear_in"}, {"dof": "gear_in", "v": 1.0}]),
        "initial[1].dof",
        "not already set",
    );
    // A spring between a turning and a sliding DOF: a torque against a length.
    assert_issue(
        |v| {
            v["dofs"][1]["motion"] = json!("translation");
            v["springs"][0]["to"] = json!("gear_in");
        },
        "springs[0].to",
        "a DOF that moves as from = \"gear_out\" does (translation)",
    );
    assert_parse_error(
        |v| v["dofs"][0]["motion"] = json!("rotating"),
        "dofs[0].motion",
        "unknown variant `rotating`, expected `rotation` or `translation`",
    );
}

#[test]
fn physical_quantities_must_have_their_signs() {
    assert_issue(
        |v| v["dofs"][0]["inertia"] = json!(0.0),
        "dofs[0].inertia",
        "> 0",
    );
    assert_issue(
        |v| v["dofs"][1]["inertia"] = json!(-0.5),
        "dofs[1].inertia",
        "> 0",
    );
    assert_issue(
        |v| v["meshes"][0]["driver_radius"] = json!(0.0),
        "meshes[0].driver_radius",
        "> 0",
    );
    assert_issue(
        |v| v["meshes"][0]["driven_radius"] = json!(-1.0),
        "meshes[0].driven_radius",
        "> 0",
    );
    assert_issue(
        |v| v["meshes"][0]["backlash"] = json!(-1e-3),
        "meshes[0].backlash",
        ">= 0",
    );
    assert_issue(
        |v| v["meshes"][0]["stiffness"] = json!(0.0),
        "meshes[0].stiffness",
        "> 0",
    );
    assert_issue(
        |v| v["meshes"][0]["damping"] = json!(-1.0),
        "meshes[0].damping",
        ">= 0",
    );
    assert_issue(
        |v| v["meshes"][0]["alpha"] = json!(1.5),
        "meshes[0].alpha",
        "[0, 1]",
    );
    assert_issue(
        |v| v["springs"][0]["stiffness"] = json!(-10.0),
        "springs[0].stiffness",
        ">= 0",
    );
    assert_issue(
        |v| v["springs"][0]["damping"] = json!(-1.0),
        "springs[0].damping",
        ">= 0",
    );
    assert_issue(|v| v["dofs"] = json!([]), "dofs", "at least one DOF");
}

#[test]
fn solver_options_must_be_usable() {
    assert_issue(|v| v["solver"]["dt"] = json!(0.0), "solver.dt", "> 0");
    assert_issue(
        |v| v["solver"]["t_end"] = json!(-1.0),
        "solver.t_end",
        "> 0",
    );
    assert_issue(|v| v["solver"]["dt"] = json!(10.0), "solver.dt", "<= t_end");
    assert_issue(|v| v["solver"]["tol"] = json!(0.0), "solver.tol", "(0, 1)");
    assert_issue(
        |v| v["solver"]["max_iter"] = json!(0),
        "solver.max_iter",
        "at least 1",
    );
    assert_issue(
        |v| v["solver"]["scheme"] = json!("newmark"),
        "solver.gamma",
        "required",
    );
    assert_issue(
        |v| {
            v["solver"]["scheme"] = json!("newmark");
            v["solver"]["gamma"] = json!(0.4);
            v["solver"]["beta"] = json!(0.25);
        },
        "solver.gamma",
        ">= 1/2",
    );
    assert_issue(
        |v| v["solver"]["beta"] = json!(0.3),
        "solver.beta",
        "belongs to scheme \"newmark\"",
    );
    assert_issue(
        |v| v["solver"]["scheme"] = json!("generalized_alpha"),
        "solver.rho_inf",
        "required",
    );
    assert_issue(
        |v| {
            v["solver"]["scheme"] = json!("generalized_alpha");
            v["solver"]["rho_inf"] = json!(1.5);
        },
        "solver.rho_inf",
        "[0, 1]",
    );
    assert_issue(
        |v| {
            v["solver"]["scheme"] = json!("hht");
            v["solver"]["hht_alpha"] = json!(0.1);
        },
        "solver.hht_alpha",
        "[-1/3, 0]",
    );
    assert_issue(
        |v| v["solver"]["rho_inf"] = json!(0.5),
        "solver.rho_inf",
        "belongs to scheme \"generalized_alpha\"",
    );
}

#[test]
fn signal_times_must_increase_and_match_values() {
    let steps = |times: Value, values: Value| {
        move |v: &mut Value| {
            v["loads"][0]["signal"] = json!({"kind": "steps", "times": times, "values": values})
        }
    };
    assert_issue(
        steps(json!([0.0, 2.0, 1.0]), json!([1.0, 2.0, 3.0])),
        "loads[0].signal.times[2]",
        "strictly increasing",
    );
    assert_issue(
        steps(json!([0.0, 0.0]), json!([1.0, 2.0])),
        "loads[0].signal.times[1]",
        "strictly increasing",
    );
    assert_issue(
        steps(json!([0.0, 1.0]), json!([1.0])),
        "loads[0].signal.values",
        "2 values",
    );
    assert_issue(
        steps(json!([]), json!([])),
        "loads[0].signal.times",
        "at least one",
    );
}

#[test]
fn loads_of_the_angle_need_orders_and_a_cycle_that_make_sense() {
    let signal = |signal: Value| move |v: &mut Value| v["loads"][0]["signal"] = signal;
    let orders = |order: f64, amplitude: f64| {
        signal(json!({"kind": "orders", "harmonics": [
            {"order": 2.0, "amplitude": 10.0},
            {"order": order, "amplitude": amplitude, "phase": 0.1}
        ]}))
    };
    assert_issue(
        orders(0.0, 1.0),
        "loads[0].signal.harmonics[1].order",
        "> 0",
    );
    assert_issue(
        orders(-0.5, 1.0),
        "loads[0].signal.harmonics[1].order",
        "> 0",
    );
    assert_issue(
        orders(0.5, -1.0),
        "loads[0].signal.harmonics[1].amplitude",
        ">= 0",
    );
    assert_issue(
        signal(json!({"kind": "orders", "offset": 5.0, "harmonics": []})),
        "loads[0].signal.harmonics",
        "at least one order",
    );
    let four_pi = 4.0 * std::f64::consts::PI;
    let table = |period: f64, angles: Value, values: Value| {
        signal(json!({"kind": "angle_table", "period": period, "angles": angles, "values": values}))
    };
    assert_issue(
        table(0.0, json!([0.0, 1.0]), json!([1.0, 2.0])),
        "loads[0].signal.period",
        "> 0",
    );
    assert_issue(
        table(four_pi, json!([0.0, 2.0, 1.0]), json!([1.0, 2.0, 3.0])),
        "loads[0].signal.angles[2]",
        "strictly increasing",
    );
    assert_issue(
        table(four_pi, json!([0.0, 1.0]), json!([1.0])),
        "loads[0].signal.values",
        "2 values",
    );
    assert_issue(
        table(four_pi, json!([0.0]), json!([1.0])),
        "loads[0].signal.angles",
        "at least 2 angles",
    );
    // More than one cycle, and a whole cycle that does not close.
    assert_issue(
        table(four_pi, json!([0.0, 5.0, 13.0]), json!([1.0, 2.0, 1.0])),
        "loads[0].signal.angles",
        "at most one period",
    );
    assert_issue(
        table(four_pi, json!([0.0, 5.0, four_pi]), json!([1.0, 2.0, 3.0])),
        "loads[0].signal.values[2]",
        "the first value 1",
    );
    // A torque of the angle turns with a turning DOF only.
    assert_issue(
        |v: &mut Value| {
            v["dofs"][0]["motion"] = json!("translation");
            v["dofs"][1]["motion"] = json!("translation");
            v["springs"][0]["from"] = json!("gear_out");
            v["loads"][0]["signal"] =
                json!({"kind": "orders", "harmonics": [{"order": 2.0, "amplitude": 1.0}]});
        },
        "loads[0].signal.kind",
        "a signal of time on a sliding DOF",
    );
}

#[test]
fn shape_errors_name_their_field() {
    assert_parse_error(
        |v| v["meshes"][0]["backlash"] = json!("1mm"),
        "meshes[0].backlash",
        "invalid type: string",
    );
    assert_parse_error(
        |v| v["meshes"][0]["lash"] = json!(1.0),
        "meshes[0].lash",
        "unknown field `lash`",
    );
    assert_parse_error(
        |v| {
            v["dofs"][0]
                .as_object_mut()
                .unwrap()
                .remove("inertia")
                .map(|_| ())
                .unwrap()
        },
        "dofs[0]",
        "missing field `inertia`",
    );
    assert_parse_error(
        |v| v["loads"][0]["signal"]["kind"] = json!("square"),
        "loads[0].signal.kind",
        "unknown variant `square`",
    );
    assert_parse_error(
        |v| v["loads"][0]["signal"]["period"] = json!(1.0),
        "loads[0].signal",
        "unknown field `period`",
    );
    assert_parse_error(
        |v| v["solver"]["scheme"] = json!("euler"),
        "solver.scheme",
        "unknown variant `euler`",
    );
    assert_parse_error(
        |v| v["solver"]["max_iter"] = json!(-3),
        "solver.max_iter",
        "invalid value",
    );
    assert_parse_error(
        |v| v["surprise"] = json!(true),
        "surprise",
        "unknown field `surprise`",
    );
}

#[test]
fn non_finite_numbers_cannot_be_written() {
    // JSON has no NaN or Infinity: as words they are syntax errors, as strings type errors,
    // and exponents beyond f64 are out of range.
    let text = base()
        .to_string()
        .replace("\"inertia\":0.5", "\"inertia\":NaN");
    assert!(matches!(
        Model::from_json(&text, "t"),
        Err(LoadError::Parse { .. })
    ));
    let text = base()
        .to_string()
        .replace("\"inertia\":0.5", "\"inertia\":1e999");
    let err = Model::from_json(&text, "t").unwrap_err();
    assert!(err.to_string().contains("dofs[0].inertia"), "{err}");
    assert_parse_error(
        |v| v["dofs"][0]["inertia"] = json!("Infinity"),
        "dofs[0].inertia",
        "invalid type: string",
    );
}

#[test]
fn every_issue_is_reported_at_once() {
    let err = error_of(|v| {
        v["dofs"][0]["inertia"] = json!(0.0);
        v["meshes"][0]["backlash"] = json!(-1.0);
        v["solver"]["dt"] = json!(-1.0);
    });
    let LoadError::Invalid { issues, .. } = &err else {
        panic!("{err}")
    };
    assert_eq!(issues.len(), 3, "{err}");
    let text = err.to_string();
    assert!(
        text.contains("meshes[0].backlash: expected a finite number >= 0, found -1"),
        "{text}"
    );
}

/// JSON has no NaN or infinity, though Python's and JavaScript's writers put them in: each is
/// named as what it is, at its field's path, with its place in a file (not in a dict's text).
#[test]
fn a_nan_or_an_infinity_is_named_with_its_path() {
    let text = base()
        .to_string()
        .replace("\"backlash\":0.001", "\"backlash\": TOKEN");
    assert!(text.contains("TOKEN"));
    for token in ["NaN", "Infinity", "-Infinity"] {
        let model = text.replace("TOKEN", token);
        for (source, placed) in [("test.json", true), ("<dict>", false)] {
            let Err(e @ LoadError::Parse { .. }) = Model::from_json(&model, source) else {
                panic!("{token} parses")
            };
            let message = e.to_string();
            assert!(
                message.contains(&format!(
                    "meshes[0].backlash: expected a finite number, found {token}: JSON has no \
                     NaN or infinity"
                )),
                "{message}"
            );
            assert_eq!(message.contains(" at line 1 column "), placed, "{message}");
        }
    }
}
