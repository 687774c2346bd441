//! The case file as written (docs/cases.md): reading with errors that name the file, the
//! line and column and the case, and writing that keeps every field.
//!
//! `params`, `input` and `expected` are kept as JSON objects here, exactly as read; their typed
//! meaning is extracted per case by [`crate::parity::cases::input`]. Unknown fields (the format is extended by
//! adding fields) are kept in `extra` and written back.

use crate::error::{Error, Result};
use serde_json::{Map, Value};
use std::path::Path;

/// The value of the top-level `format` field.
pub const FORMAT_NAME: &str = "flyonic-cases";
/// The format version this module reads and writes.
pub const FORMAT_VERSION: u64 = 1;

/// An optional tolerance override (`"tolerance": {"rtol": 1e-10, "atol": 1e-14}`), a field added
/// to the format: either key may be absent, keeping the default of the function.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ToleranceOverride {
    /// Relative tolerance, finite and ≥ 0.
    pub rtol: Option<f64>,
    /// Absolute tolerance, finite and ≥ 0.
    pub atol: Option<f64>,
}

/// One document of cases.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseFile {
    /// Format version (always [`FORMAT_VERSION`] once read).
    pub version: u64,
    /// Who produced `expected`, if given.
    pub source: Option<String>,
    /// File-wide tolerance override (added field).
    pub tolerance: Option<ToleranceOverride>,
    /// Other top-level fields, kept as read.
    pub extra: Map<String, Value>,
    /// The cases, in file order.
    pub cases: Vec<Case>,
}

/// One case: a function, its parameters, inputs and optionally the reference outputs.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// Identifier, unique within its file.
    pub id: String,
    /// The function name (`fn`), see [`crate::parity::cases::Function`]; kept as text so unknown names survive.
    pub fn_name: String,
    /// `params` as written (absent ⇒ every default).
    pub params: Option<Map<String, Value>>,
    /// `input` as written.
    pub input: Map<String, Value>,
    /// `expected` as written; `None` in an input-only case (key absent or `null`).
    pub expected: Option<Map<String, Value>>,
    /// Per-case tolerance override (added field).
    pub tolerance: Option<ToleranceOverride>,
    /// Outputs deliberately absent from `expected` (added field `unchecked_outputs`).
    pub unchecked_outputs: Option<Vec<String>>,
    /// Other fields (e.g. `derivation`), kept as read.
    pub extra: Map<String, Value>,
}

impl Case {
    /// A case without params and expected values.
    pub fn new(id: impl Into<String>, fn_name: impl Into<String>, input: Map<String, Value>) -> Self {
        Case {
            id: id.into(),
            fn_name: fn_name.into(),
            params: None,
            input,
            expected: None,
            tolerance: None,
            unchecked_outputs: None,
            extra: Map::new(),
        }
    }

    /// The outputs listed in `unchecked_outputs` (empty if absent).
    pub fn unchecked(&self) -> &[String] {
        self.unchecked_outputs.as_deref().unwrap_or(&[])
    }

    /// The case as one JSON object (fields in the order `id, fn, params, input, expected, …`).
    pub fn to_value(&self) -> Value {
        Value::Object(
            self.pairs()
                .into_iter()
                .map(|(k, v)| (k.to_string(), v))
                .collect(),
        )
    }

    /// The case as compact JSON text (what the Julia harness is given).
    pub fn to_json_string(&self) -> String {
        self.to_value().to_string()
    }

    fn pairs(&self) -> Vec<(&str, Value)> {
        let mut p: Vec<(&str, Value)> = vec![
            ("id", Value::String(self.id.clone())),
            ("fn", Value::String(self.fn_name.clone())),
        ];
        if let Some(params) = &self.params {
            p.push(("params", Value::Object(params.clone())));
        }
        p.push(("input", Value::Object(self.input.clone())));
        if let Some(expected) = &self.expected {
            p.push(("expected", Value::Object(expected.clone())));
        }
        if let Some(t) = &self.tolerance {
            p.push(("tolerance", tolerance_value(t)));
        }
        if let Some(u) = &self.unchecked_outputs {
            p.push((
                "unchecked_outputs",
                Value::Array(u.iter().cloned().map(Value::String).collect()),
            ));
        }
        for (k, v) in &self.extra {
            p.push((k.as_str(), v.clone()));
        }
        p
    }
}

impl CaseFile {
    /// An empty file with the given `source`.
    pub fn new(source: Option<String>) -> Self {
        CaseFile {
            version: FORMAT_VERSION,
            source,
            tolerance: None,
            extra: Map::new(),
            cases: Vec::new(),
        }
    }

    /// Read and parse a case file. Errors name the file (and, for syntax errors, line, column
    /// and the nearest case id).
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::from_json_str(&text, &path.display().to_string())
    }

    /// Parse JSON text; `origin` names the source in errors.
    ///
    /// JSON has no NaN or Infinity: the literals `NaN`/`Infinity` and numbers beyond f64
    /// (`1e999`) are syntax errors, reported with their line and column.
    pub fn from_json_str(text: &str, origin: &str) -> Result<Self> {
        let value = parse_json(text, origin)?;
        Self::from_value(value).map_err(|e| at(origin, e))
    }

    /// Build from a parsed JSON document. Errors name the field (and the case id).
    pub fn from_value(value: Value) -> Result<Self> {
        let Value::Object(mut top) = value else {
            return Err(Error::invalid(
                "document",
                type_name(&value),
                "must be a JSON object with `format`, `version` and `cases`",
            ));
        };
        match top.remove("format") {
            Some(Value::String(s)) if s == FORMAT_NAME => {}
            Some(v) => {
                return Err(Error::invalid(
                    "format",
                    snippet(&v),
                    format!("must be \"{FORMAT_NAME}\""),
                ))
            }
            None => {
                return Err(Error::invalid(
                    "format",
                    "(missing)",
                    format!("must be \"{FORMAT_NAME}\""),
                ))
            }
        }
        let version = match top.remove("version") {
            Some(v) if v.as_u64() == Some(FORMAT_VERSION) => FORMAT_VERSION,
            Some(v) => {
                return Err(Error::invalid(
                    "version",
                    snippet(&v),
                    format!("must be {FORMAT_VERSION} (the version this build reads)"),
                ))
            }
            None => {
                return Err(Error::invalid(
                    "version",
                    "(missing)",
                    format!("must be {FORMAT_VERSION}"),
                ))
            }
        };
        let source = match top.remove("source") {
            None => None,
            Some(Value::String(s)) => Some(s),
            Some(v) => return Err(Error::invalid("source", snippet(&v), "must be a string")),
        };
        let tolerance = match top.remove("tolerance") {
            None => None,
            Some(v) => Some(parse_tolerance("tolerance", &v)?),
        };
        let cases_value = top
            .remove("cases")
            .ok_or_else(|| Error::invalid("cases", "(missing)", "must be a list of case objects"))?;
        let Value::Array(list) = cases_value else {
            return Err(Error::invalid(
                "cases",
                type_name(&cases_value),
                "must be a list of case objects",
            ));
        };
        let mut cases = Vec::with_capacity(list.len());
        let mut seen = std::collections::HashSet::new();
        for (i, v) in list.into_iter().enumerate() {
            let case = parse_case(i, v)?;
            if !seen.insert(case.id.clone()) {
                return Err(Error::invalid(
                    format!("case '{}': id", case.id),
                    format!("'{}'", case.id),
                    format!("must be unique in the file (cases[{i}] repeats it)"),
                ));
            }
            cases.push(case);
        }
        Ok(CaseFile {
            version,
            source,
            tolerance,
            extra: top,
            cases,
        })
    }

    /// The file as pretty JSON: two-space indentation, lists of numbers on one line, every f64 in
    /// its shortest round-trip form, top-level and case fields in the order of the format.
    pub fn to_json_string(&self) -> String {
        let mut top: Vec<(&str, Value)> = vec![
            ("format", Value::String(FORMAT_NAME.into())),
            ("version", Value::from(self.version)),
        ];
        if let Some(s) = &self.source {
            top.push(("source", Value::String(s.clone())));
        }
        if let Some(t) = &self.tolerance {
            top.push(("tolerance", tolerance_value(t)));
        }
        for (k, v) in &self.extra {
            top.push((k.as_str(), v.clone()));
        }
        let mut out = String::from("{\n");
        for (k, v) in &top {
            out.push_str("  ");
            push_key(&mut out, k);
            write_value(&mut out, v, 2);
            out.push_str(",\n");
        }
        out.push_str("  \"cases\": [");
        for (i, case) in self.cases.iter().enumerate() {
            out.push_str(if i == 0 { "\n    " } else { ",\n    " });
            write_pairs(&mut out, &case.pairs(), 4);
        }
        out.push_str(if self.cases.is_empty() {
            "]\n}\n"
        } else {
            "\n  ]\n}\n"
        });
        out
    }

    /// Write [`Self::to_json_string`] to `path` atomically (temporary file in the same folder, then
    /// rename), so a reader never sees a half-written file.
    pub fn write_atomic(&self, path: &Path) -> Result<()> {
        crate::io::write_atomic(path, self.to_json_string().as_bytes())
    }
}

/// Parse JSON text into a value; a syntax error names `origin`, the line and column, the nearest
/// case id before it, and reminds that JSON has no NaN or Infinity.
pub fn parse_json(text: &str, origin: &str) -> Result<Value> {
    serde_json::from_str(text).map_err(|e| {
        let mut message = e.to_string();
        if let Some(id) = nearest_case_id(text, e.line(), e.column()) {
            message.push_str(&format!(" (in or after case '{id}')"));
        }
        if e.is_syntax() {
            message.push_str(
                "; note: JSON has no NaN or Infinity literals and every number must fit in an f64; an expected \
                 value may be the string \"NaN\", \"inf\" or \"-inf\" (docs/cases.md)",
            );
        }
        Error::Parse {
            path: origin.into(),
            message,
        }
    })
}

/// Parse JSON text that must be one object (e.g. the `expected` object returned by the Julia
/// harness).
pub fn parse_json_object(text: &str, origin: &str) -> Result<Map<String, Value>> {
    match parse_json(text, origin)? {
        Value::Object(m) => Ok(m),
        other => Err(Error::Parse {
            path: origin.into(),
            message: format!("expected a JSON object, got {}", type_name(&other)),
        }),
    }
}

/// Attach the file to an error that does not name one yet.
pub fn at(origin: &str, e: Error) -> Error {
    match e {
        Error::Parse { .. } | Error::Io { .. } => e,
        other => Error::Parse {
            path: origin.into(),
            message: other.to_string(),
        },
    }
}

/// A short JSON rendering of `v` for error messages (at most about 80 characters).
pub fn snippet(v: &Value) -> String {
    let s = v.to_string();
    if s.chars().count() > 80 {
        let head: String = s.chars().take(77).collect();
        format!("{head}...")
    } else {
        s
    }
}

/// The JSON type of `v`, with an article: "a string", "an array", ...
pub fn type_name(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// Parse a tolerance override object; `field` names it in errors.
pub fn parse_tolerance(field: &str, v: &Value) -> Result<ToleranceOverride> {
    let Value::Object(m) = v else {
        return Err(Error::invalid(
            field,
            snippet(v),
            "must be an object {\"rtol\": r, \"atol\": a}",
        ));
    };
    let mut t = ToleranceOverride::default();
    for (k, x) in m {
        let slot = match k.as_str() {
            "rtol" => &mut t.rtol,
            "atol" => &mut t.atol,
            _ => {
                return Err(Error::invalid(
                    format!("{field}.{k}"),
                    snippet(x),
                    "unknown key (allowed: rtol, atol)",
                ))
            }
        };
        match x.as_f64() {
            Some(n) if x.is_number() && n.is_finite() && n >= 0.0 => *slot = Some(n),
            _ => {
                return Err(Error::invalid(
                    format!("{field}.{k}"),
                    snippet(x),
                    "must be a finite number >= 0",
                ))
            }
        }
    }
    Ok(t)
}

fn tolerance_value(t: &ToleranceOverride) -> Value {
    let mut m = Map::new();
    if let Some(r) = t.rtol {
        m.insert("rtol".into(), Value::from(r));
    }
    if let Some(a) = t.atol {
        m.insert("atol".into(), Value::from(a));
    }
    Value::Object(m)
}

fn parse_case(index: usize, v: Value) -> Result<Case> {
    let Value::Object(mut m) = v else {
        return Err(Error::invalid(
            format!("cases[{index}]"),
            snippet(&v),
            "must be a case object",
        ));
    };
    let id = match m.remove("id") {
        Some(Value::String(s)) if !s.is_empty() => s,
        Some(v) => {
            return Err(Error::invalid(
                format!("cases[{index}].id"),
                snippet(&v),
                "must be a non-empty string",
            ))
        }
        None => {
            return Err(Error::invalid(
                format!("cases[{index}].id"),
                "(missing)",
                "required (a string)",
            ))
        }
    };
    let name = |field: &str| format!("case '{id}': {field}");
    let fn_name = match m.remove("fn") {
        Some(Value::String(s)) => s,
        Some(v) => {
            return Err(Error::invalid(
                name("fn"),
                snippet(&v),
                "must be a string (the function name)",
            ))
        }
        None => {
            return Err(Error::invalid(
                name("fn"),
                "(missing)",
                format!(
                    "required (one of {})",
                    crate::parity::cases::Function::known_names()
                ),
            ))
        }
    };
    let object = |field: &str, v: Value| match v {
        Value::Object(o) => Ok(o),
        other => Err(Error::invalid(
            name(field),
            snippet(&other),
            "must be a JSON object",
        )),
    };
    let params = m.remove("params").map(|v| object("params", v)).transpose()?;
    let input = match m.remove("input") {
        Some(v) => object("input", v)?,
        None => {
            return Err(Error::invalid(
                name("input"),
                "(missing)",
                "required (a JSON object)",
            ))
        }
    };
    // `"expected": null` is an input-only case, as if the key were absent.
    let expected = match m.remove("expected") {
        None | Some(Value::Null) => None,
        Some(v) => Some(object("expected", v)?),
    };
    let tolerance = m
        .remove("tolerance")
        .map(|v| parse_tolerance(&name("tolerance"), &v))
        .transpose()?;
    let unchecked_outputs = match m.remove("unchecked_outputs") {
        None => None,
        Some(Value::Array(a)) => {
            let mut names = Vec::with_capacity(a.len());
            for (j, x) in a.into_iter().enumerate() {
                match x {
                    Value::String(s) => names.push(s),
                    other => {
                        return Err(Error::invalid(
                            name(&format!("unchecked_outputs[{j}]")),
                            snippet(&other),
                            "must be an output name (a string)",
                        ))
                    }
                }
            }
            Some(names)
        }
        Some(other) => {
            return Err(Error::invalid(
                name("unchecked_outputs"),
                snippet(&other),
                "must be a list of output names",
            ))
        }
    };
    Ok(Case {
        id,
        fn_name,
        params,
        input,
        expected,
        tolerance,
        unchecked_outputs,
        extra: m,
    })
}

/// The id of the last case whose `"id"` key appears before (line, column) in `text`.
fn nearest_case_id(text: &str, line: usize, column: usize) -> Option<String> {
    let mut offset = 0;
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            offset += column.min(l.len());
            break;
        }
        offset += l.len();
    }
    let head = text.get(..offset.min(text.len()))?;
    let mut search = head;
    while let Some(k) = search.rfind("\"id\"") {
        let rest = head[k + 4..].trim_start();
        if let Some(rest) = rest.strip_prefix(':') {
            if let Some(rest) = rest.trim_start().strip_prefix('"') {
                if let Some(end) = rest.find('"') {
                    return Some(rest[..end].to_string());
                }
            }
        }
        search = &head[..k];
    }
    None
}

fn push_key(out: &mut String, k: &str) {
    out.push_str(&Value::String(k.to_string()).to_string());
    out.push_str(": ");
}

/// Numbers, booleans and null: lists of these are written on one line (lists of strings are not).
fn is_inline(v: &Value) -> bool {
    matches!(v, Value::Number(_) | Value::Bool(_) | Value::Null)
}

fn write_pairs(out: &mut String, pairs: &[(&str, Value)], indent: usize) {
    if pairs.is_empty() {
        out.push_str("{}");
        return;
    }
    out.push_str("{\n");
    for (i, (k, v)) in pairs.iter().enumerate() {
        out.push_str(&" ".repeat(indent + 2));
        push_key(out, k);
        write_value(out, v, indent + 2);
        out.push_str(if i + 1 < pairs.len() { ",\n" } else { "\n" });
    }
    out.push_str(&" ".repeat(indent));
    out.push('}');
}

/// Pretty-print `v` at `indent`: objects one key per line, lists of numbers on one line.
fn write_value(out: &mut String, v: &Value, indent: usize) {
    match v {
        Value::Object(m) => {
            let pairs: Vec<(&str, Value)> = m.iter().map(|(k, v)| (k.as_str(), v.clone())).collect();
            write_pairs(out, &pairs, indent);
        }
        Value::Array(a) if a.iter().all(is_inline) => {
            out.push('[');
            for (i, x) in a.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                out.push_str(&x.to_string());
            }
            out.push(']');
        }
        Value::Array(a) => {
            out.push_str("[\n");
            for (i, x) in a.iter().enumerate() {
                out.push_str(&" ".repeat(indent + 2));
                write_value(out, x, indent + 2);
                out.push_str(if i + 1 < a.len() { ",\n" } else { "\n" });
            }
            out.push_str(&" ".repeat(indent));
            out.push(']');
        }
        scalar => out.push_str(&scalar.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_case_id_finds_the_enclosing_case() {
        let text = "{\"cases\": [\n {\"id\": \"a\"},\n {\"id\": \"b\", \"x\": NaN}]}";
        assert_eq!(nearest_case_id(text, 3, 18).as_deref(), Some("b"));
        assert_eq!(nearest_case_id(text, 1, 3), None);
    }

    #[test]
    fn pretty_output_is_valid_json_with_inline_number_lists() {
        let v: Value =
            serde_json::from_str(r#"{"a": [[1, 2.5], [3, -0.0]], "b": {"c": "x\"y"}, "d": []}"#).unwrap();
        let mut s = String::new();
        write_value(&mut s, &v, 0);
        assert!(s.contains("[1, 2.5]"), "{s}");
        let back: Value = serde_json::from_str(&s).unwrap();
        assert_eq!(back, v);
    }
}
