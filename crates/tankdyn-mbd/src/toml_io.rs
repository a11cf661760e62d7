//! The mechanism file format (TOML): parsing with line numbers, CSV tables through a caller's
//! resolver (the library does no file I/O), and mapping validation problems back to the file
//! line and key.

use crate::error::{MbdError, Problem};
use crate::function::FunctionSpec;
use crate::model::{CompileOptions, Model};
use crate::spec::{ForceSpec, MechanismSpec};
use std::collections::HashMap;

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let off = offset.min(text.len());
    let before = &text[..off];
    let line = before.matches('\n').count() + 1;
    let col = before.rfind('\n').map(|p| off - p).unwrap_or(off + 1);
    (line, col)
}

/// Parses a plain mechanism file (syntax, types, unknown keys) into a spec. Errors carry line
/// and column. A number written with its provenance, `{ value = …, status = …, source = … }`
/// (the shipped `examples/mbd` files), is the application's form: `tankdyn mbd run`
/// (`tankdyn_sim::mechanism::load`) reads it with tankdyn-spec's `Document`; here it is a type
/// error.
pub fn load_mechanism(text: &str) -> Result<MechanismSpec, MbdError> {
    toml::from_str::<MechanismSpec>(text).map_err(|e| {
        let (line, column) = match e.span() {
            Some(s) => {
                let (l, c) = line_col(text, s.start);
                (Some(l), Some(c))
            }
            None => (None, None),
        };
        MbdError::Parse {
            line,
            column,
            message: e.message().trim().to_string(),
        }
    })
}

/// CSV files named by a spec's `csv` functions.
pub fn csv_files(spec: &MechanismSpec) -> Vec<String> {
    let mut out = Vec::new();
    let mut add = |f: &FunctionSpec| {
        if let FunctionSpec::Csv { file, .. } = f {
            if !out.contains(file) {
                out.push(file.clone());
            }
        }
    };
    for j in &spec.joints {
        if let Some(d) = &j.drive {
            add(&d.function);
        }
    }
    for f in &spec.forces {
        match f {
            ForceSpec::SpringDamper {
                actuator: Some(a), ..
            } => add(a),
            ForceSpec::Force { magnitude, .. } | ForceSpec::Torque { magnitude, .. } => {
                add(magnitude)
            }
            _ => {}
        }
    }
    out
}

/// Parses, resolves CSV files with `resolver` (file name → text), compiles and assembles.
/// Validation problems get the line and column of their key in `text`.
pub fn load_mechanism_with(
    text: &str,
    resolver: Option<&dyn Fn(&str) -> Result<String, String>>,
) -> Result<Model, MbdError> {
    let spec = load_mechanism(text)?;
    let mut csv = HashMap::new();
    let mut problems = Vec::new();
    for f in csv_files(&spec) {
        match resolver {
            Some(r) => match r(&f) {
                Ok(t) => {
                    csv.insert(f, t);
                }
                Err(e) => problems.push(Problem {
                    path: format!("csv `{f}`"),
                    rule: format!("cannot be read: {e}"),
                    line: None,
                    column: None,
                }),
            },
            None => {}
        }
    }
    if !problems.is_empty() {
        return Err(MbdError::Invalid { problems });
    }
    match spec.compile_with(&CompileOptions {
        assemble: true,
        csv: Some(csv),
    }) {
        Err(MbdError::Invalid { problems }) => Err(MbdError::Invalid {
            problems: locate(text, problems),
        }),
        Err(MbdError::Assembly {
            element,
            residual,
            iterations,
            ..
        }) => {
            // element is `joint[equation]`: find the joint's table in the file
            let joint = element.split('[').next().unwrap_or("");
            let line = spec
                .joints
                .iter()
                .position(|j| j.name == joint)
                .and_then(|i| {
                    let p = Problem {
                        path: format!("joint[{i}].name"),
                        rule: String::new(),
                        line: None,
                        column: None,
                    };
                    locate(text, vec![p])[0].line
                });
            Err(MbdError::Assembly {
                element,
                residual,
                iterations,
                line,
            })
        }
        other => other,
    }
}

/// Adds line/column to problems whose path can be found in the TOML text.
pub fn locate(text: &str, mut problems: Vec<Problem>) -> Vec<Problem> {
    let Ok(doc) = toml_edit::Document::parse(text) else {
        return problems;
    };
    for p in problems.iter_mut() {
        if let Some(off) = find_path(doc.as_item(), &p.path) {
            let (l, c) = line_col(text, off);
            p.line = Some(l);
            p.column = Some(c);
        }
    }
    problems
}

enum Seg {
    Key(String),
    Index(usize),
}

fn segments(path: &str) -> Vec<Seg> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let mut rest = part;
        if let Some(b) = rest.find('[') {
            if b > 0 {
                out.push(Seg::Key(rest[..b].to_string()));
            }
            rest = &rest[b..];
            while let Some(stripped) = rest.strip_prefix('[') {
                let e = stripped.find(']').unwrap_or(stripped.len());
                if let Ok(i) = stripped[..e].parse() {
                    out.push(Seg::Index(i));
                }
                rest = stripped.get(e + 1..).unwrap_or("");
            }
        } else if !rest.is_empty() {
            out.push(Seg::Key(rest.to_string()));
        }
    }
    out
}

/// Byte offset of the deepest part of `path` that exists (key span preferred).
fn find_path(root: &toml_edit::Item, path: &str) -> Option<usize> {
    use toml_edit::{Item, Value};
    #[derive(Clone, Copy)]
    enum Node<'a> {
        I(&'a Item),
        T(&'a toml_edit::Table),
        V(&'a Value),
    }
    let mut node = Node::I(root);
    let mut best: Option<usize> = None;
    for seg in segments(path) {
        let next: Option<(Node, Option<usize>)> = match (&seg, node) {
            (Seg::Key(k), Node::I(it)) => {
                it.as_table_like()
                    .and_then(|t| t.get_key_value(k))
                    .map(|(key, item)| {
                        (
                            Node::I(item),
                            key.span().map(|s| s.start).or(item.span().map(|s| s.start)),
                        )
                    })
            }
            (Seg::Key(k), Node::T(t)) => t.get_key_value(k).map(|(key, item)| {
                (
                    Node::I(item),
                    key.span().map(|s| s.start).or(item.span().map(|s| s.start)),
                )
            }),
            (Seg::Key(k), Node::V(v)) => v
                .as_inline_table()
                .and_then(|t| t.get_key_value(k))
                .map(|(key, item)| (Node::I(item), key.span().map(|s| s.start))),
            (Seg::Index(i), Node::I(it)) => {
                if let Some(aot) = it.as_array_of_tables() {
                    aot.get(*i).map(|t| (Node::T(t), t.span().map(|s| s.start)))
                } else if let Some(arr) = it.as_array() {
                    arr.get(*i).map(|v| (Node::V(v), v.span().map(|s| s.start)))
                } else {
                    None
                }
            }
            (Seg::Index(_), Node::T(_)) => None,
            (Seg::Index(i), Node::V(v)) => v
                .as_array()
                .and_then(|a| a.get(*i))
                .map(|v| (Node::V(v), v.span().map(|s| s.start))),
        };
        match next {
            Some((n, off)) => {
                node = n;
                if off.is_some() {
                    best = off;
                }
            }
            None => break,
        }
    }
    best
}
