//! The model format's JSON Schema ([`Model::schema`]) and its documentation.
//!
//! docs/model-format.md documents every field of the format, and only those: each field the
//! records declare (enumerated from the schema) has a table row in its section whose first cell
//! names it in backticks, and that row names each value an enumerated field takes; each
//! backticked name in the first cell of a field table is a field. And the schema an editor is
//! given accepts every fixture and refuses what the parser refuses.

use std::collections::{BTreeMap, BTreeSet};

use drivetrain::Model;
use serde_json::Value;

/// Every field of the schema by its path, indices written `[]` (`meshes[].stiffness`,
/// `clutches[].stages[].until`, `loads[].signal.kind`), with the string values it may take.
fn fields() -> BTreeMap<String, BTreeSet<String>> {
    let schema = Model::schema();
    let mut out = BTreeMap::new();
    walk(&schema, &schema["$defs"], "", &mut out);
    out
}

fn resolve<'a>(node: &'a Value, defs: &'a Value) -> &'a Value {
    match node.get("$ref").and_then(Value::as_str) {
        Some(r) => &defs[r.trim_start_matches("#/$defs/")],
        None => node,
    }
}

fn alternatives(node: &Value) -> impl Iterator<Item = &Value> {
    ["oneOf", "anyOf", "allOf"]
        .into_iter()
        .filter_map(|k| node.get(k).and_then(Value::as_array))
        .flatten()
}

fn walk(node: &Value, defs: &Value, path: &str, out: &mut BTreeMap<String, BTreeSet<String>>) {
    let node = resolve(node, defs);
    for alt in alternatives(node) {
        walk(alt, defs, path, out);
    }
    if let Some(items) = node.get("items") {
        walk(items, defs, &format!("{path}[]"), out);
    }
    for (name, sub) in node
        .get("properties")
        .and_then(Value::as_object)
        .into_iter()
        .flatten()
    {
        let at = if path.is_empty() {
            name.clone()
        } else {
            format!("{path}.{name}")
        };
        let entry = out.entry(at.clone()).or_default();
        values(sub, defs, entry);
        walk(sub, defs, &at, out);
    }
}

/// The string values a field's schema enumerates (`enum`, `const`, through references and
/// alternatives).
fn values(node: &Value, defs: &Value, out: &mut BTreeSet<String>) {
    let node = resolve(node, defs);
    if let Some(c) = node.get("const").and_then(Value::as_str) {
        out.insert(c.to_owned());
    }
    for v in node
        .get("enum")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
    {
        if let Some(v) = v.as_str() {
            out.insert(v.to_owned());
        }
    }
    for alt in alternatives(node) {
        values(alt, defs, out);
    }
}

/// A table row of the docs: the names its first cell gives in backticks (indices written
/// `[]`) and the whole row.
struct Row {
    names: Vec<String>,
    text: String,
}

/// The rows of the field tables of docs/model-format.md by section: the top level under `""`,
/// the others under the backticked name of their `##` heading (`meshes[]`, `solver`). A
/// section runs to the next `##` heading and holds its `###` subsections; the model's part of
/// the page ends at the next `#` heading. A field table is headed `| field |`, its rows naming
/// fields by their path in the section; or `| field of `a`, `b` |` for a record that sits at
/// several paths, its rows naming them under each (`a.x` and `b.x` for a row `x`).
fn sections() -> BTreeMap<String, Vec<Row>> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/model-format.md");
    let text = std::fs::read_to_string(path).expect("docs/model-format.md is readable");
    let mut out: BTreeMap<String, Vec<Row>> = BTreeMap::new();
    let mut section = None;
    // In a table: `Some(None)` for a table of anything else, `Some(Some(under))` for a field
    // table, with the paths its rows are under.
    let mut table: Option<Option<Vec<String>>> = None;
    for line in text.lines().skip(1) {
        if line.starts_with("# ") {
            break;
        }
        if let Some(heading) = line.strip_prefix("## ") {
            section = if heading == "Top level" {
                Some(String::new())
            } else {
                backticked(heading).into_iter().next()
            };
            continue;
        }
        let Some(cells) = line.strip_prefix('|') else {
            table = None;
            continue;
        };
        let first = cells.split('|').next().unwrap_or_default().trim();
        let Some(kind) = &table else {
            table = Some(first.starts_with("field").then(|| backticked(first)));
            continue;
        };
        if let (Some(under), Some(s)) = (kind, &section) {
            let names = backticked(first);
            let names = if under.is_empty() {
                names
            } else {
                under
                    .iter()
                    .flat_map(|u| names.iter().map(move |n| format!("{u}.{n}")))
                    .collect()
            };
            out.entry(s.clone()).or_default().push(Row {
                names,
                text: line.to_owned(),
            });
        }
    }
    out
}

/// The backticked names of `text`, their indices written `[]`.
fn backticked(text: &str) -> Vec<String> {
    text.split('`')
        .skip(1)
        .step_by(2)
        .map(|name| {
            let mut plain = String::new();
            let mut inside = false;
            for c in name.chars() {
                match c {
                    '[' => {
                        inside = true;
                        plain.push_str("[]");
                    }
                    ']' => inside = false,
                    _ if !inside => plain.push(c),
                    _ => {}
                }
            }
            plain
        })
        .collect()
}

/// The section a field belongs to (its first segment, or the top level for a top-level field)
/// and its path in that section.
fn place(path: &str) -> (String, String) {
    match path.split_once('.') {
        Some((section, rest)) => (section.to_owned(), rest.to_owned()),
        None => (String::new(), path.to_owned()),
    }
}

#[test]
fn every_field_of_the_model_format_has_a_row_in_its_section() {
    let sections = sections();
    let mut missing = Vec::new();
    for (path, values) in &fields() {
        let (section, name) = place(path);
        let rows = sections.get(&section).map_or(&[][..], Vec::as_slice);
        let Some(row) = rows.iter().find(|r| r.names.contains(&name)) else {
            missing.push(format!("{path}: no row in section `{section}`"));
            continue;
        };
        for v in values {
            if !row.text.contains(&format!("`{v}`")) && !row.text.contains(&format!("`\"{v}\"`")) {
                missing.push(format!("{path}: its row does not name the value `{v}`"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "docs/model-format.md misses:\n  {}",
        missing.join("\n  ")
    );
}

#[test]
fn every_field_row_of_the_docs_is_a_field_of_the_model_format() {
    let fields = fields();
    let mut stale = Vec::new();
    for (section, rows) in sections() {
        let known: Vec<String> = fields
            .keys()
            .map(|p| place(p))
            .filter(|(s, _)| *s == section)
            .map(|(_, name)| name)
            .collect();
        if known.is_empty() {
            continue;
        }
        for row in &rows {
            for name in &row.names {
                if !known.contains(name) {
                    stale.push(format!("`{section}`: `{name}`"));
                }
            }
        }
    }
    assert!(
        stale.is_empty(),
        "docs/model-format.md has rows for fields the model format does not have:\n  {}",
        stale.join("\n  ")
    );
}

#[test]
fn the_walk_finds_fields_at_every_depth() {
    // The walk itself: a nested record, an internally tagged enum's fields and an
    // enumeration's values are all reached, so the tests above cannot pass on an empty walk.
    let fields = fields();
    for path in [
        "name",
        "solver.adaptive.dt_min",
        "clutches[].stages[].until",
        "meshes[].transmission_error.harmonics[].order",
        "loads[].signal.omega",
    ] {
        assert!(
            fields.contains_key(path),
            "{path} not found in {:?}",
            fields.keys()
        );
    }
    let kinds: Vec<&str> = fields["loads[].signal.kind"]
        .iter()
        .map(String::as_str)
        .collect();
    assert_eq!(
        kinds,
        [
            "angle_table",
            "constant",
            "harmonic",
            "orders",
            "steps",
            "table"
        ]
    );
}

/// The problems the schema finds in `value` at `path`: an unknown or missing field, a value of
/// the wrong type or outside an enumeration. It reads the parts of JSON Schema that schemars
/// writes for these records: `$ref`, `oneOf`/`anyOf` (one must fit), `properties` with
/// `required` and `additionalProperties: false`, `items`, `type`, `const`, `enum`.
fn check(value: &Value, node: &Value, defs: &Value, path: &str) -> Vec<String> {
    let node = resolve(node, defs);
    for key in ["oneOf", "anyOf"] {
        if let Some(alts) = node.get(key).and_then(Value::as_array) {
            let fits: Vec<Vec<String>> = alts.iter().map(|a| check(value, a, defs, path)).collect();
            if fits.iter().any(Vec::is_empty) {
                break;
            }
            let best = fits.into_iter().min_by_key(Vec::len).unwrap_or_default();
            return best;
        }
    }
    let mut problems = Vec::new();
    if let Some(c) = node.get("const")
        && c != value
    {
        problems.push(format!("{path}: expected {c}, found {value}"));
    }
    if let Some(e) = node.get("enum").and_then(Value::as_array)
        && !e.contains(value)
    {
        problems.push(format!("{path}: {value} is not one of {e:?}"));
    }
    if let Some(t) = node.get("type") {
        let types: Vec<&str> = match t {
            Value::Array(a) => a.iter().filter_map(Value::as_str).collect(),
            _ => t.as_str().into_iter().collect(),
        };
        let fits = |t: &str| match t {
            "null" => value.is_null(),
            "boolean" => value.is_boolean(),
            "integer" => value.is_u64() || value.is_i64(),
            "number" => value.is_number(),
            "string" => value.is_string(),
            "array" => value.is_array(),
            "object" => value.is_object(),
            _ => false,
        };
        if !types.iter().any(|t| fits(t)) {
            problems.push(format!("{path}: expected {types:?}, found {value}"));
        }
    }
    if let (Some(items), Some(list)) = (node.get("items"), value.as_array()) {
        for (i, v) in list.iter().enumerate() {
            problems.extend(check(v, items, defs, &format!("{path}[{i}]")));
        }
    }
    if let Some(object) = value.as_object() {
        let properties = node.get("properties").and_then(Value::as_object);
        for (key, v) in object {
            match properties.and_then(|p| p.get(key)) {
                Some(sub) => problems.extend(check(v, sub, defs, &format!("{path}.{key}"))),
                None if node.get("additionalProperties") == Some(&Value::Bool(false)) => {
                    problems.push(format!("{path}.{key}: not a field"));
                }
                None => {}
            }
        }
        for key in node
            .get("required")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
        {
            if let Some(key) = key.as_str().filter(|k| !object.contains_key(*k)) {
                problems.push(format!("{path}.{key}: required"));
            }
        }
    }
    problems
}

fn validate(model: &Value) -> Vec<String> {
    let schema = Model::schema();
    check(model, &schema, &schema["$defs"], "")
}

fn fixtures() -> Vec<(String, Value)> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures");
    let mut out: Vec<(String, Value)> = std::fs::read_dir(dir)
        .expect("fixtures/ is readable")
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .map(|p| {
            let text = std::fs::read_to_string(&p).expect("a fixture is readable");
            let json = serde_json::from_str(&text).expect("a fixture is JSON");
            (p.display().to_string(), json)
        })
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

#[test]
fn the_schema_accepts_every_fixture() {
    let fixtures = fixtures();
    assert!(fixtures.len() >= 10, "{} fixtures", fixtures.len());
    for (path, model) in &fixtures {
        let problems = validate(model);
        assert!(problems.is_empty(), "{path}: {problems:?}");
    }
}

#[test]
fn the_schema_refuses_what_the_parser_refuses() {
    let (_, base) = fixtures()
        .into_iter()
        .find(|(p, _)| p.ends_with("driveline_tip_in.json"))
        .expect("the driveline fixture");
    type Edit = fn(&mut Value);
    let edits: [(&str, Edit); 5] = [
        ("a misspelt field", |m| m["solver"]["max_iters"] = 30.into()),
        ("a missing field", |m| {
            m["dofs"][0].as_object_mut().map(|d| d.remove("inertia"));
        }),
        ("a number as text", |m| {
            m["meshes"][0]["backlash"] = "1mm".into()
        }),
        ("an unknown scheme", |m| {
            m["solver"]["scheme"] = "euler".into()
        }),
        ("an unknown signal", |m| {
            m["loads"][0]["signal"]["kind"] = "ramp".into()
        }),
    ];
    for (what, edit) in edits {
        let mut model = base.clone();
        edit(&mut model);
        assert!(
            Model::from_json(&model.to_string(), "edited").is_err(),
            "the parser takes {what}"
        );
        assert!(!validate(&model).is_empty(), "the schema takes {what}");
    }
}
