//! Reading description files: TOML with spans, `include`, per-parameter provenance and
//! command-line overrides, into one JSON tree that serde turns into typed specs, with the
//! file and line of every key kept for error messages.
//!
//! Rules of the format (all description files: vehicles, scenarios):
//! * A table may say `include = "other.toml"` (or a list of files): the other file's root table
//!   is merged under this table, and keys written next to `include` override the included ones.
//!   Paths are relative to the including file. Included files may include further files;
//!   cycles are an error.
//! * A parameter may carry its provenance: `mass = { value = 41500, status = "FIRM",
//!   source = "..." }` (status FIRM, EST, CALIBRATED or DERIVED; an optional `note`). The value
//!   is used as if written plainly and the provenance is kept beside it.
//! * `--set path=value` overrides one key (`hull.mass=45000`, `suspension.station[2].x=1.2`);
//!   the value is read as a TOML value (`45000`, `true`, `"text"`, `[1, 2]`); a bare word that is
//!   not TOML is taken as a string.

use std::collections::{BTreeMap, HashMap};

use serde_json::{Map, Value};
use tankdyn_core::{Provenance, Status};
use toml_edit::{Item, Key};

use crate::{Problem, SpecError};

/// Finds and reads a file named in an `include` (or a vehicle named by a scenario).
pub trait Resolver {
    /// Reads `name` as seen from the file `from` (its display name). Returns the display name of
    /// the file found (used in messages and as the base of its own includes) and its text.
    /// `builtin:` names and names inside built-in files never reach it.
    fn read(&self, from: &str, name: &str) -> Result<(String, String), String>;

    /// What makes two display names the same file, for the cycle check: by default the name
    /// with `.` and `..` resolved ([`normalise_path`]); a resolver of real files gives the
    /// canonical path, so links are seen through too.
    fn identity(&self, found: &str) -> String {
        normalise_path(found)
    }
}

/// Where a key was written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Origin {
    File { file: String, line: usize },
    Set(String),
}

impl std::fmt::Display for Origin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Origin::File { file, line } => write!(f, "{file}:{line}"),
            Origin::Set(s) => write!(f, "--set {s}"),
        }
    }
}

/// A loaded description: the merged tree, where each key came from, and the provenance of the
/// parameters that carry one.
#[derive(Debug, Clone)]
pub struct Document {
    /// Display name of the top file.
    pub file: String,
    pub tree: Value,
    pub origins: HashMap<String, Origin>,
    pub provenance: BTreeMap<String, Provenance>,
}

const PARAM_KEYS: [&str; 4] = ["value", "status", "source", "note"];

impl Document {
    /// Parses `text` (display name `file`), resolving includes through `resolver`.
    pub fn load(file: &str, text: &str, resolver: &dyn Resolver) -> Result<Self, SpecError> {
        let mut doc = Document {
            file: file.to_string(),
            tree: Value::Object(Map::new()),
            origins: HashMap::new(),
            provenance: BTreeMap::new(),
        };
        let mut problems = Vec::new();
        let mut inc = Includes {
            stack: vec![(resolver.identity(file), file.to_string())],
            files: 1,
            bytes: text.len(),
        };
        let tree = load_file(file, text, "", resolver, &mut inc, &mut doc, &mut problems);
        if !problems.is_empty() {
            return Err(SpecError { problems });
        }
        doc.tree = Value::Object(tree);
        Ok(doc)
    }

    /// Where `path` was written; for a key that is missing, the nearest parent that exists.
    pub fn origin(&self, path: &str) -> Origin {
        let mut p = path.to_string();
        loop {
            if let Some(o) = self.origins.get(&p) {
                return o.clone();
            }
            match parent(&p) {
                Some(q) => p = q,
                None => {
                    return Origin::File {
                        file: self.file.clone(),
                        line: 1,
                    };
                }
            }
        }
    }

    /// Drops the provenance of `path` and of everything under it (a value replaced).
    fn forget_provenance(&mut self, path: &str) {
        self.provenance.retain(|k, _| !is_under(k, path));
    }

    /// A problem located at `path`.
    pub fn problem(&self, path: &str, rule: impl Into<String>) -> Problem {
        Problem {
            origin: self.origin(path).to_string(),
            key: path.to_string(),
            rule: rule.into(),
        }
    }

    /// Applies `path=value` (the text of one `--set`).
    pub fn set(&mut self, assignment: &str) -> Result<(), Problem> {
        self.set_as(assignment, assignment)
    }

    /// Applies `path=value`, which the user wrote as `written` (a scenario's
    /// `vehicle.hull.mass=1` is the vehicle's `hull.mass=1`): messages quote `written`.
    pub fn set_as(&mut self, assignment: &str, written: &str) -> Result<(), Problem> {
        let bad = |rule: &str| Problem {
            origin: format!("--set {written}"),
            key: assignment
                .split('=')
                .next()
                .unwrap_or("")
                .trim()
                .to_string(),
            rule: rule.to_string(),
        };
        let (path, raw) = assignment
            .split_once('=')
            .ok_or_else(|| bad("must be written PATH=VALUE"))?;
        let path = path.trim();
        let raw = raw.trim();
        let segments = parse_path(path).ok_or_else(|| bad("is not a valid key path"))?;
        let value =
            parse_value(raw).map_err(|x| bad(&format!("must be a finite number (got {x})")))?;
        let mut node = &mut self.tree;
        // Tables the override creates are written by it (an unknown key names the --set).
        let mut here = String::new();
        let mut created = Vec::new();
        for (i, seg) in segments.iter().enumerate() {
            let last = i + 1 == segments.len();
            node = match seg {
                Seg::Key(k) => {
                    let obj = node
                        .as_object_mut()
                        .ok_or_else(|| bad("names a key inside something that is not a table"))?;
                    if last {
                        obj.insert(k.clone(), value.clone());
                        break;
                    }
                    here = join(&here, k);
                    if !obj.contains_key(k) {
                        created.push(here.clone());
                    }
                    obj.entry(k.clone())
                        .or_insert_with(|| Value::Object(Map::new()))
                }
                Seg::Index(n) => {
                    let arr = node
                        .as_array_mut()
                        .ok_or_else(|| bad("indexes something that is not a list"))?;
                    let len = arr.len();
                    let slot = arr.get_mut(*n).ok_or_else(|| {
                        bad(&format!(
                            "index {n} is out of range (the list has {len} entries)"
                        ))
                    })?;
                    if last {
                        *slot = value.clone();
                        break;
                    }
                    here = format!("{here}[{n}]");
                    slot
                }
            };
        }
        for c in created {
            self.origins.insert(c, Origin::Set(written.to_string()));
        }
        // The value replaces what the file wrote there, elements and subkeys included.
        self.origins.retain(|k, _| !is_under(k, path));
        self.origins
            .insert(path.to_string(), Origin::Set(written.to_string()));
        self.forget_provenance(path);
        self.provenance.insert(
            path.to_string(),
            Provenance {
                status: tankdyn_core::Status::User,
                source: format!("--set {assignment}"),
            },
        );
        Ok(())
    }

    /// Deserializes the tree into `T`, turning serde's complaint into a located problem.
    pub fn parse<T: serde::de::DeserializeOwned>(&self) -> Result<T, SpecError> {
        match serde_path_to_error::deserialize::<_, T>(&self.tree) {
            Ok(v) => Ok(v),
            Err(e) => {
                let mut path = e.path().to_string();
                if path == "." {
                    path.clear();
                }
                let msg = e.inner().to_string();
                // For an unknown key the path names the table; point at the key itself.
                if let Some(rest) = msg.strip_prefix("unknown field `") {
                    if let Some(k) = rest.split('`').next() {
                        let last = path.rsplit(['.', '[']).next().unwrap_or("");
                        if last != k {
                            path = join(&path, k);
                        }
                    }
                }
                // Inside a table read as a tagged choice (`[[force]]` with `type = …`) serde
                // names only the table: find the one value under it that the complaint is
                // about.
                if let Some(p) = self.offending_value(&path, &msg) {
                    path = p;
                }
                Err(SpecError {
                    problems: vec![self.problem(&path, humanise(&msg))],
                })
            }
        }
    }
}

impl Document {
    /// The path of the single value under the table at `path` that serde's complaint `msg`
    /// ("invalid type: string \"x\", expected f64") quotes, when `path` is a table.
    fn offending_value(&self, path: &str, msg: &str) -> Option<String> {
        let what = msg
            .strip_prefix("invalid type: ")
            .or_else(|| msg.strip_prefix("invalid value: "))?
            .split(", expected")
            .next()?;
        let matches = |v: &Value| -> bool {
            if let Some(q) = what.strip_prefix("string ") {
                return v.as_str().is_some_and(|s| format!("{s:?}") == q);
            }
            let num = |p: &str| what.strip_prefix(p).map(|n| n.trim_matches('`'));
            if let Some(n) = num("integer ") {
                return (v.is_i64() || v.is_u64()) && v.to_string() == n;
            }
            if let Some(n) = num("floating point ") {
                return v
                    .as_f64()
                    .zip(n.parse::<f64>().ok())
                    .is_some_and(|(a, b)| a == b)
                    && v.is_f64();
            }
            if let Some(b) = num("boolean ") {
                return v.as_bool().is_some_and(|x| x.to_string() == b);
            }
            match what {
                "sequence" => v.is_array(),
                "map" => v.is_object(),
                _ => false,
            }
        };
        let mut node = &self.tree;
        if !path.is_empty() {
            for seg in parse_path(path)? {
                node = match seg {
                    Seg::Key(k) => node.get(&k)?,
                    Seg::Index(i) => node.get(i)?,
                };
            }
        }
        node.as_object()?;
        let mut found = Vec::new();
        leaves_where(node, path, &matches, &mut found);
        (found.len() == 1).then(|| found.remove(0))
    }
}

/// The paths of the values under `v` (at `path`) for which `pred` holds, tables searched
/// through.
fn leaves_where(v: &Value, path: &str, pred: &dyn Fn(&Value) -> bool, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let p = join(path, k);
                if pred(x) {
                    out.push(p);
                } else {
                    leaves_where(x, &p, pred, out);
                }
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                let p = format!("{path}[{i}]");
                if pred(x) {
                    out.push(p);
                } else {
                    leaves_where(x, &p, pred, out);
                }
            }
        }
        _ => {}
    }
}

/// serde's words for a wrong type in the words of a description file.
pub(crate) fn humanise(msg: &str) -> String {
    if let Some(n) = msg
        .strip_prefix("invalid length ")
        .and_then(|r| r.strip_suffix(", expected fewer elements in array"))
    {
        return format!("has {n} elements, more than it takes");
    }
    msg.replace("invalid type: integer", "wrong type: a whole number")
        .replace("invalid type: floating point", "wrong type: a number")
        .replace("invalid type: string", "wrong type: a string")
        .replace("invalid type: boolean", "wrong type: true/false")
        .replace("invalid type: map", "wrong type: a table")
        .replace("invalid type: sequence", "wrong type: a list")
}

/// Whether the key path `k` is `path` or lies under it (`path.x`, `path[2]`).
fn is_under(k: &str, path: &str) -> bool {
    k == path
        || k.strip_prefix(path)
            .is_some_and(|r| r.starts_with('.') || r.starts_with('['))
}

fn join(parent: &str, key: &str) -> String {
    if parent.is_empty() {
        key.to_string()
    } else {
        format!("{parent}.{key}")
    }
}

fn parent(path: &str) -> Option<String> {
    if path.is_empty() {
        return None;
    }
    if path.ends_with(']') {
        let i = path.rfind('[')?;
        return Some(path[..i].to_string());
    }
    match path.rfind('.') {
        Some(i) => Some(path[..i].to_string()),
        None => Some(String::new()),
    }
}

enum Seg {
    Key(String),
    Index(usize),
}

fn parse_path(path: &str) -> Option<Vec<Seg>> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let (name, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if name.is_empty() {
            return None;
        }
        out.push(Seg::Key(name.to_string()));
        while !rest.is_empty() {
            let close = rest.find(']')?;
            let n: usize = rest.get(1..close)?.parse().ok()?;
            out.push(Seg::Index(n));
            rest = &rest[close + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return None;
            }
        }
    }
    Some(out)
}

/// The value of a `--set`; `Err` with the first NaN or infinity in it (no key takes one).
fn parse_value(raw: &str) -> Result<Value, f64> {
    match raw.parse::<toml_edit::Value>() {
        Ok(v) => match non_finite(&v) {
            Some(x) => Err(x),
            None => Ok(value_to_json(&v)),
        },
        Err(_) => Ok(Value::String(raw.to_string())),
    }
}

/// The first NaN or infinity in a TOML value.
fn non_finite(v: &toml_edit::Value) -> Option<f64> {
    match v {
        toml_edit::Value::Float(f) if !f.value().is_finite() => Some(*f.value()),
        toml_edit::Value::Array(a) => a.iter().find_map(non_finite),
        toml_edit::Value::InlineTable(t) => t.iter().find_map(|(_, x)| non_finite(x)),
        _ => None,
    }
}

fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// Most files one description may nest through `include` (the built-in vehicles nest 2).
pub const MAX_INCLUDE_DEPTH: usize = 16;
/// Most files one description may read through its includes, repeats counted (the T-72
/// reads 11); includes that repeat at every level grow exponentially without it.
pub const MAX_INCLUDED_FILES: usize = 1000;
/// Most bytes of text one description may read through its includes.
pub const MAX_INCLUDED_BYTES: usize = 64 << 20;

/// The include chain being read and what it has read so far.
struct Includes {
    /// (identity, display name) from the top file to the file being read.
    stack: Vec<(String, String)>,
    files: usize,
    bytes: usize,
}

impl Includes {
    /// `a → b → c`, then `tail` when given.
    fn chain(&self, tail: Option<&str>) -> String {
        let mut names: Vec<&str> = self.stack.iter().map(|(_, d)| d.as_str()).collect();
        names.extend(tail);
        names.join(" → ")
    }
}

/// The text of an included file: a `builtin:` name, a name inside a built-in file (the
/// built-ins include each other), else the caller's resolver.
fn read_include(
    resolver: &dyn Resolver,
    from: &str,
    name: &str,
) -> Result<(String, String), String> {
    if let Some(b) = name.strip_prefix("builtin:") {
        return match crate::builtin::text(b) {
            Some(t) => Ok((builtin_name(b), t.to_string())),
            None => Err(format!(
                "there is no built-in file `{b}` (built-in vehicles: {})",
                crate::builtin::VEHICLES.join(", ")
            )),
        };
    }
    if from.starts_with("builtin:")
        && let Some(t) = crate::builtin::text(name)
    {
        return Ok((builtin_name(name), t.to_string()));
    }
    resolver.read(from, name)
}

/// `builtin:t72.toml` for `t72` or `t72.toml`.
pub(crate) fn builtin_name(name: &str) -> String {
    if name.ends_with(".toml") {
        format!("builtin:{name}")
    } else {
        format!("builtin:{name}.toml")
    }
}

/// `a/./b/../c` → `a/c`: the same file named two ways is one file for the cycle check
/// (symbolic links are the resolver's [`Resolver::identity`]).
pub fn normalise_path(path: &str) -> String {
    let absolute = path.starts_with('/');
    let mut parts: Vec<&str> = Vec::new();
    for p in path.split('/') {
        match p {
            "" | "." => {}
            ".." => {
                if parts.last().is_some_and(|l| *l != "..") {
                    parts.pop();
                } else if !absolute {
                    parts.push("..");
                }
            }
            _ => parts.push(p),
        }
    }
    let joined = parts.join("/");
    if absolute {
        format!("/{joined}")
    } else if joined.is_empty() {
        ".".to_string()
    } else {
        joined
    }
}

/// The dotted key written at byte `offset` of `text`, for a syntax error that has only a
/// position: the table header above it (arrays of tables numbered, `suspension.station[2]`)
/// joined with the key on that line, or on the nearest line above it that has one (a value
/// continued over lines); a header line gives the header. `None` where no key is written
/// (junk at the top of a file). A heuristic over lines, good for a message only: the file
/// does not parse, so there is no tree to ask.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[offset..].find('\n').map_or(text.len(), |i| offset + i);
    let mut headers = Headers::default();
    let mut table = String::new();
    let mut last_key: Option<String> = None;
    for l in text[..line_start].lines() {
        if let Some(h) = headers.read(l) {
            table = h;
            last_key = None;
        } else if let Some(k) = key_of_line(l) {
            last_key = Some(k);
        }
    }
    let line = &text[line_start..line_end];
    if let Some(h) = headers.read(line) {
        return Some(h);
    }
    let key = key_of_line(line).or(last_key)?;
    Some(join(&table, &key))
}

/// The table headers of a file read line by line, for [`key_at`].
#[derive(Default)]
struct Headers {
    /// Each array of tables seen: its name as written (`s.arm`) → the path of its current
    /// element (`s[1].arm[0]`).
    current: HashMap<String, String>,
    /// Elements so far of each array of tables, by the path of the array (`s[1].arm`).
    count: HashMap<String, usize>,
}

impl Headers {
    /// The path of the table a header line opens (`[a.b]` after `[[a]]` is `a[i].b`), or
    /// `None` when the line is not a header (a key, or a continued array such as `[0.0, 1.0],`).
    fn read(&mut self, line: &str) -> Option<String> {
        let l = line.trim();
        let (inner, rest, array) = if let Some(r) = l.strip_prefix("[[") {
            let (i, rest) = r.split_once("]]")?;
            (i, rest, true)
        } else {
            let (i, rest) = l.strip_prefix('[')?.split_once(']')?;
            (i, rest, false)
        };
        let rest = rest.trim_start();
        if !(rest.is_empty() || rest.starts_with('#')) || !is_key(inner) {
            return None;
        }
        let name = dotted(inner);
        // The innermost array of tables this header lies in (not itself, for a new element).
        let mut path = name.clone();
        let mut best = 0;
        for (a, at) in &self.current {
            let inside = name == *a || name.starts_with(&format!("{a}."));
            if inside && a.len() > best && !(array && name == *a) {
                best = a.len();
                path = format!("{at}{}", &name[a.len()..]);
            }
        }
        if array {
            let n = self
                .count
                .entry(path.clone())
                .and_modify(|n| *n += 1)
                .or_insert(0);
            path = format!("{path}[{n}]");
            // A new element starts its nested arrays afresh.
            let under = format!("{name}.");
            self.current.retain(|a, _| !a.starts_with(&under));
            self.current.insert(name, path.clone());
        }
        Some(path)
    }
}

/// Whether `k` is a key as written in TOML: bare parts or quoted ones, joined by dots.
fn is_key(k: &str) -> bool {
    let k = dotted(k);
    !k.is_empty()
        && k.split('.')
            .all(|p| !p.is_empty() && p.chars().all(|c| c.is_alphanumeric() || "_- ".contains(c)))
}

/// The key of a `key = value` line (quotes and spaces around dots removed).
fn key_of_line(l: &str) -> Option<String> {
    let l = l.trim_start();
    if l.starts_with('#') || l.starts_with('[') {
        return None;
    }
    let (k, _) = l.split_once('=')?;
    is_key(k).then(|| dotted(k))
}

/// `a . "b" ` → `a.b`.
fn dotted(k: &str) -> String {
    k.split('.')
        .map(|p| p.trim().trim_matches('"').trim_matches('\''))
        .collect::<Vec<_>>()
        .join(".")
}

fn load_file(
    file: &str,
    text: &str,
    prefix: &str,
    resolver: &dyn Resolver,
    stack: &mut Includes,
    doc: &mut Document,
    problems: &mut Vec<Problem>,
) -> Map<String, Value> {
    let parsed = match toml_edit::Document::parse(text) {
        Ok(d) => d,
        Err(e) => {
            let at = e.span().map_or(0, |s| s.start);
            let line = line_of(text, at);
            let key = key_at(text, at).map(|k| join(prefix, &k));
            let message = e.message().trim_end().to_string();
            problems.push(Problem {
                origin: format!("{file}:{line}"),
                rule: match &key {
                    Some(_) => format!("is not valid TOML: {message}"),
                    None => format!("is not valid TOML (the line names no key): {message}"),
                },
                key: key.unwrap_or_default(),
            });
            return Map::new();
        }
    };
    let mut ctx = Ctx {
        file,
        text,
        resolver,
        stack,
        doc,
        problems,
    };
    ctx.table(
        parsed
            .as_table()
            .iter()
            .map(|(k, _)| k.to_string())
            .collect(),
        parsed.as_table(),
        prefix,
    )
}

struct Ctx<'a> {
    file: &'a str,
    text: &'a str,
    resolver: &'a dyn Resolver,
    stack: &'a mut Includes,
    doc: &'a mut Document,
    problems: &'a mut Vec<Problem>,
}

/// Either kind of TOML table.
trait TableLike {
    fn entry(&self, key: &str) -> Option<(&Key, &Item)>;
}
impl TableLike for toml_edit::Table {
    fn entry(&self, key: &str) -> Option<(&Key, &Item)> {
        self.get_key_value(key)
    }
}
impl TableLike for toml_edit::InlineTable {
    fn entry(&self, key: &str) -> Option<(&Key, &Item)> {
        self.get_key_value(key)
    }
}

impl Ctx<'_> {
    fn origin_at(&self, span: Option<std::ops::Range<usize>>) -> Origin {
        Origin::File {
            file: self.file.to_string(),
            line: span.map(|s| line_of(self.text, s.start)).unwrap_or(1),
        }
    }

    fn table(&mut self, keys: Vec<String>, t: &dyn TableLike, prefix: &str) -> Map<String, Value> {
        let mut out = Map::new();
        // Includes first, so that the keys written here override them.
        if let Some((k, item)) = t.entry("include") {
            let here = self.origin_at(k.span());
            let key = join(prefix, "include");
            let problem = |rule: String| Problem {
                origin: here.to_string(),
                key: key.clone(),
                rule,
            };
            let names: Vec<String> = match item.as_value() {
                Some(toml_edit::Value::String(s)) => vec![s.value().clone()],
                Some(toml_edit::Value::Array(a)) if a.iter().all(|v| v.as_str().is_some()) => a
                    .iter()
                    .filter_map(|v| v.as_str().map(str::to_string))
                    .collect(),
                _ => {
                    self.problems.push(problem(
                        "must be a file name or a list of file names".into(),
                    ));
                    Vec::new()
                }
            };
            for name in names {
                if self.stack.stack.len() >= MAX_INCLUDE_DEPTH {
                    self.problems.push(problem(format!(
                        "nests includes deeper than {MAX_INCLUDE_DEPTH} files ({}); is there a cycle through a link?",
                        self.stack.chain(Some(&name))
                    )));
                    break;
                }
                if self.stack.files >= MAX_INCLUDED_FILES {
                    self.problems.push(problem(format!(
                        "reads more than {MAX_INCLUDED_FILES} files through includes (repeated includes at every level?)"
                    )));
                    break;
                }
                let (found, text) = match read_include(self.resolver, self.file, &name) {
                    Ok(x) => x,
                    Err(e) => {
                        self.problems
                            .push(problem(format!("cannot read `{name}`: {e}")));
                        continue;
                    }
                };
                let id = self.resolver.identity(&found);
                if self.stack.stack.iter().any(|(i, _)| *i == id) {
                    self.problems.push(problem(format!(
                        "includes `{found}` again, a cycle: {}",
                        self.stack.chain(Some(&found))
                    )));
                    continue;
                }
                self.stack.files += 1;
                self.stack.bytes += text.len();
                if self.stack.bytes > MAX_INCLUDED_BYTES {
                    self.problems.push(problem(format!(
                        "reads more than {} MiB of text through includes",
                        MAX_INCLUDED_BYTES >> 20
                    )));
                    break;
                }
                self.stack.stack.push((id, found.clone()));
                let sub = load_file(
                    &found,
                    &text,
                    prefix,
                    self.resolver,
                    self.stack,
                    self.doc,
                    self.problems,
                );
                self.stack.stack.pop();
                for (k, v) in sub {
                    merge(&mut out, k, v);
                }
            }
        }
        for key in keys {
            if key == "include" {
                continue;
            }
            let Some((k, item)) = t.entry(&key) else {
                continue;
            };
            let path = join(prefix, &key);
            let origin = self.origin_at(k.span().or_else(|| item.span()));
            self.doc.origins.insert(path.clone(), origin);
            // A value written here replaces an included one, and its provenance with it
            // (a table merges: only the keys written in it replace).
            if !matches!(item, Item::Table(_))
                && !matches!(item, Item::Value(toml_edit::Value::InlineTable(t)) if !is_parameter(t))
            {
                self.doc.forget_provenance(&path);
            }
            let v = self.item(item, &path);
            merge(&mut out, key, v);
        }
        out
    }

    fn item(&mut self, item: &Item, path: &str) -> Value {
        match item {
            Item::None => Value::Null,
            Item::Value(v) => self.value(v, path),
            Item::Table(t) => {
                let keys = t.iter().map(|(k, _)| k.to_string()).collect();
                Value::Object(self.table(keys, t, path))
            }
            Item::ArrayOfTables(a) => Value::Array(
                a.iter()
                    .enumerate()
                    .map(|(i, t)| {
                        let p = format!("{path}[{i}]");
                        let origin = self.origin_at(t.span());
                        self.doc.origins.insert(p.clone(), origin);
                        let keys = t.iter().map(|(k, _)| k.to_string()).collect();
                        Value::Object(self.table(keys, t, &p))
                    })
                    .collect(),
            ),
        }
    }

    fn value(&mut self, v: &toml_edit::Value, path: &str) -> Value {
        match v {
            toml_edit::Value::InlineTable(t) => {
                let keys: Vec<String> = t.iter().map(|(k, _)| k.to_string()).collect();
                if is_parameter(t) {
                    return self.parameter(t, path);
                }
                Value::Object(self.table(keys, t, path))
            }
            toml_edit::Value::Array(a) => Value::Array(
                a.iter()
                    .enumerate()
                    .map(|(i, x)| {
                        let p = format!("{path}[{i}]");
                        let origin = self.origin_at(x.span());
                        self.doc.origins.insert(p.clone(), origin);
                        self.value(x, &p)
                    })
                    .collect(),
            ),
            toml_edit::Value::Float(f) if !f.value().is_finite() => {
                // No key of any description takes NaN or an infinity.
                let here = self.origin_at(v.span());
                self.problems.push(Problem {
                    origin: here.to_string(),
                    key: path.to_string(),
                    rule: format!("must be a finite number (got {})", f.value()),
                });
                value_to_json(v)
            }
            other => value_to_json(other),
        }
    }

    /// `{ value = …, status = "…", source = "…" }`.
    fn parameter(&mut self, t: &toml_edit::InlineTable, path: &str) -> Value {
        let here = self.origin_at(t.span());
        let status = t.get("status").and_then(|s| s.as_str());
        let source = t.get("source").and_then(|s| s.as_str()).unwrap_or("");
        match status {
            Some(s) => {
                let st = match s {
                    "FIRM" => Some(Status::Firm),
                    "EST" => Some(Status::Est),
                    "CALIBRATED" => Some(Status::Calibrated),
                    "DERIVED" => Some(Status::Derived),
                    _ => None,
                };
                match st {
                    Some(status) => {
                        if source.trim().is_empty() {
                            self.problems.push(Problem {
                                origin: here.to_string(),
                                key: join(path, "source"),
                                rule: "must name where the value came from".into(),
                            });
                        }
                        self.doc.provenance.insert(
                            path.to_string(),
                            Provenance {
                                status,
                                source: source.to_string(),
                            },
                        );
                    }
                    None => self.problems.push(Problem {
                        origin: here.to_string(),
                        key: join(path, "status"),
                        rule: format!("must be one of FIRM, EST, CALIBRATED, DERIVED (got `{s}`)"),
                    }),
                }
            }
            None => self.problems.push(Problem {
                origin: here.to_string(),
                key: join(path, "status"),
                rule: "is required next to `value` (FIRM, EST, CALIBRATED or DERIVED)".into(),
            }),
        }
        match t.get("value") {
            Some(v) => self.value(v, path),
            None => Value::Null,
        }
    }
}

/// Whether an inline table is a parameter with provenance, `{ value = …, status = … }`.
fn is_parameter(t: &toml_edit::InlineTable) -> bool {
    t.contains_key("value") && t.iter().all(|(k, _)| PARAM_KEYS.contains(&k))
}

/// Inserts `k = v`, merging tables recursively (later keys win).
fn merge(out: &mut Map<String, Value>, k: String, v: Value) {
    match (out.get_mut(&k), v) {
        (Some(Value::Object(a)), Value::Object(b)) => {
            for (k2, v2) in b {
                merge(a, k2, v2);
            }
        }
        (_, v) => {
            out.insert(k, v);
        }
    }
}

fn value_to_json(v: &toml_edit::Value) -> Value {
    match v {
        toml_edit::Value::String(s) => Value::String(s.value().clone()),
        toml_edit::Value::Integer(i) => Value::from(*i.value()),
        toml_edit::Value::Float(f) => serde_json::Number::from_f64(*f.value())
            .map(Value::Number)
            // NaN and inf are not JSON numbers: keep them as text so validation names them.
            .unwrap_or_else(|| Value::String(f.value().to_string())),
        toml_edit::Value::Boolean(b) => Value::Bool(*b.value()),
        toml_edit::Value::Datetime(d) => Value::String(d.value().to_string()),
        toml_edit::Value::Array(a) => Value::Array(a.iter().map(value_to_json).collect()),
        toml_edit::Value::InlineTable(t) => Value::Object(
            t.iter()
                .map(|(k, v)| (k.to_string(), value_to_json(v)))
                .collect(),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn syntax_error(text: &str) -> Problem {
        let r = Document::load("f.toml", text, &crate::builtin::BuiltinResolver);
        r.unwrap_err().problems.remove(0)
    }

    #[test]
    fn syntax_errors_name_the_key() {
        let p = syntax_error("name = \"x\"\n[hull]\nmass = 1.0\nmass = 2.0\n");
        eprintln!("{p}");
        assert_eq!(
            (p.origin.as_str(), p.key.as_str()),
            ("f.toml:4", "hull.mass")
        );
        let p = syntax_error("[hull]\ncg = [0.0,\n 99999999999999999999, 1.0]\n");
        eprintln!("{p}");
        assert_eq!((p.origin.as_str(), p.key.as_str()), ("f.toml:3", "hull.cg"));
        let p = syntax_error("[[s]]\nx = 1\n[[s]]\nx = 1\n[s.arm]\nlength = 1\nlength = 2\n");
        eprintln!("{p}");
        assert_eq!(
            (p.origin.as_str(), p.key.as_str()),
            ("f.toml:7", "s[1].arm.length")
        );
        let p = syntax_error("[hull]\nmass = { value = 1, value = 2 }\n");
        eprintln!("{p}");
        assert_eq!(p.key, "hull.mass");
        let p = syntax_error("[hull\nmass = 1\n");
        eprintln!("{p}");
        assert_eq!(p.origin, "f.toml:1");
        let p = syntax_error("@@@\n");
        eprintln!("{p}");
        assert!(p.key.is_empty() && p.rule.contains("names no key"), "{p}");
        let p = syntax_error("[a]\nx = \"unterminated\n");
        eprintln!("{p}");
        assert_eq!(p.key, "a.x");
        // Nested arrays of tables restart with each element of their parent.
        let p = syntax_error("[[s]]\n[[s.arm]]\n[[s.arm]]\n[[s]]\n[[s.arm]]\nx = 1\nx = 2\n");
        eprintln!("{p}");
        assert_eq!(
            (p.origin.as_str(), p.key.as_str()),
            ("f.toml:7", "s[1].arm[0].x")
        );
        // Rows of a continued array are not headers.
        let p = syntax_error("[hull]\ncg = [\n  [0.0, 1.0],\n  [1.0, 2.0],\n]\nm = 1\nm = 2\n");
        eprintln!("{p}");
        assert_eq!((p.origin.as_str(), p.key.as_str()), ("f.toml:7", "hull.m"));
        let p = syntax_error("[hull]\ncg = [\n 1.0,\n 1.0.0,\n]\n");
        eprintln!("{p}");
        assert_eq!((p.origin.as_str(), p.key.as_str()), ("f.toml:4", "hull.cg"));
        let p = syntax_error("[a]\n[a]\n");
        eprintln!("{p}");
        assert_eq!((p.origin.as_str(), p.key.as_str()), ("f.toml:2", "a"));
    }
}
