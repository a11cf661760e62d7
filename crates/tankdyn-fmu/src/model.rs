//! What an FMU of tankdyn holds and how both sides read it: the manifest of its `resources/`
//! folder (which scenario, which overrides), the variable list (value references, causality,
//! units) that [`model_description`] writes and the FMU's binary serves, and the GUID that
//! ties the two together.

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use tankdyn_sim::{Result, SimError, Simulation};
use tankdyn_spec::{LoadedScenario, Origin};

/// The FMU's `modelIdentifier`: its binary is `binaries/linux64/tankdyn.so`.
pub const MODEL_IDENTIFIER: &str = "tankdyn";

/// The manifest's file name inside `resources/`.
pub const MANIFEST: &str = "tankdyn_fmu.toml";

/// `resources/tankdyn_fmu.toml`: the scenario file (relative to `resources/`), the
/// `PATH=VALUE` overrides it is loaded with, and the scenario or vehicle paths the FMU has as
/// parameters.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    pub scenario: String,
    #[serde(default)]
    pub sets: Vec<String>,
    #[serde(default)]
    pub params: Vec<String>,
}

/// Whether the master sets a variable or reads it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Input,
    Output,
    /// A scenario or vehicle path (`--param`, e.g. `vehicle.armament.sensors.gun_gyro.
    /// bandwidth`): set before `fmi2ExitInitializationMode`, which then prepares the scenario
    /// with it (`variability="fixed"`).
    Parameter,
    /// A parameter of the run that may change between steps (`variability="tunable"`): the
    /// built-in stabiliser's gains ([`Simulation::parameters`]), applied to the run as it is.
    Tunable,
}

/// One FMI variable: its value reference is its position in [`variables`]' list.
#[derive(Debug, Clone)]
pub struct Variable {
    /// The FMI name: the channel's name, `input.` before it for an input (the outputs carry
    /// channels of the same name: `reference_elevation_rate` is the scenario's reference
    /// plus the held input).
    pub name: String,
    /// The channel of the simulation (its input or output name).
    pub channel: String,
    /// SI unit as in `docs/channels.md` (empty: none).
    pub unit: String,
    pub description: String,
    pub causality: Causality,
    /// Position in [`Simulation::inputs`], [`Simulation::outputs`], the manifest's
    /// parameters or [`Simulation::parameters`].
    pub index: usize,
    /// The start value: 0 for an input, the files' value for a parameter, none for an output.
    pub start: Option<f64>,
}

/// The FMU's variables: `input.` and the name of each of the inputs the simulation accepts now (the gunner's reference rates;
/// the drive commands only under `armament.control = "external"`), then every output channel.
/// An input is accepted when setting it to 0 succeeds; the simulation is put back to its
/// state before the probe.
pub fn variables(sim: &mut Simulation) -> Result<Vec<Variable>> {
    let before = sim.snapshot();
    let mut vars = Vec::new();
    for (index, c) in sim.inputs().to_vec().into_iter().enumerate() {
        if sim.set_input(&c.name, 0.0).is_ok() {
            vars.push(Variable {
                name: format!("input.{}", c.name),
                channel: c.name,
                unit: c.unit,
                description: c.description,
                causality: Causality::Input,
                index,
                start: Some(0.0),
            });
        }
    }
    sim.restore(&before)?;
    vars.extend(sim.outputs().iter().enumerate().map(|(index, c)| Variable {
        name: c.name.clone(),
        channel: c.name.clone(),
        unit: c.unit.clone(),
        description: c.description.clone(),
        causality: Causality::Output,
        index,
        start: None,
    }));
    Ok(vars)
}

/// The GUID of an FMU: a hash (FNV-1a, 128 bits) of its manifest text, the model kind, the
/// output interval and the variable list, so that a binary refuses a modelDescription.xml
/// written for other resources or another build's variables.
pub fn guid(manifest_text: &str, sim: &Simulation, vars: &[Variable]) -> String {
    let mut text = format!(
        "{MODEL_IDENTIFIER} {}\n{manifest_text}\n{} {:e} {:e}\n",
        env!("CARGO_PKG_VERSION"),
        sim.kind(),
        sim.interval(),
        sim.duration()
    );
    for v in vars {
        let _ = writeln!(text, "{:?} {} [{}]", v.causality, v.name, v.unit);
    }
    let mut h: u128 = 0x6c62272e07bb014262b821756295c58d;
    for b in text.bytes() {
        h ^= b as u128;
        h = h.wrapping_mul(0x0000000001000000000000000000013B);
    }
    let s = format!("{h:032x}");
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &s[0..8],
        &s[8..12],
        &s[12..16],
        &s[16..20],
        &s[20..32]
    )
}

/// A model read from an FMU's `resources/` folder.
pub struct Loaded {
    pub resources: PathBuf,
    pub manifest_text: String,
    pub scenario: LoadedScenario,
    pub sim: Simulation,
    pub vars: Vec<Variable>,
    pub guid: String,
}

/// Reads `resources/` (the manifest, then the scenario it names, with its overrides) and
/// prepares the simulation at its initial state.
pub fn load(resources: &Path) -> Result<Loaded> {
    load_with(resources, &[])
}

/// [`load`] with more `PATH=VALUE` overrides after the manifest's (the parameters set by the
/// master); the variables' start values stay those of the files.
pub fn load_with(resources: &Path, extra: &[String]) -> Result<Loaded> {
    let mpath = resources.join(MANIFEST);
    let manifest_text = std::fs::read_to_string(&mpath)
        .map_err(|e| SimError::input(format!("{}: cannot read: {e}", mpath.display())))?;
    let m: Manifest = toml::from_str(&manifest_text)
        .map_err(|e| SimError::input(format!("{}: {e}", mpath.display())))?;
    let path = resources.join(&m.scenario).display().to_string();
    let base = tankdyn_sim::files::scenario(Some(&path), &m.sets)?;
    let sets: Vec<String> = m.sets.iter().chain(extra).cloned().collect();
    let scenario = if extra.is_empty() {
        base.clone()
    } else {
        tankdyn_sim::files::scenario(Some(&path), &sets)?
    };
    let mut sim = tankdyn_sim::prepare(&scenario)?;
    let mut vars = variables(&mut sim)?;
    for (index, p) in m.params.iter().enumerate() {
        let start = tankdyn_sim::sweep::numeric_value(&base, p).ok_or_else(|| {
            SimError::input(format!(
                "parameter `{p}`: the scenario and its vehicle have no number at this path"
            ))
        })?;
        vars.push(Variable {
            name: p.clone(),
            channel: p.clone(),
            unit: String::new(),
            description: format!(
                "scenario parameter `{p}` (docs/scenario-format.md, docs/vehicle-format.md; SI \
                 units), set before initialization; start: the files' value"
            ),
            causality: Causality::Parameter,
            index,
            start: Some(start),
        });
    }
    for (index, (name, value)) in sim.parameters().into_iter().enumerate() {
        if m.params.contains(&name) {
            return Err(SimError::input(format!(
                "parameter `{name}`: a stabiliser gain is a tunable parameter of every FMU with \
                 the built-in stabiliser already; `--param` is for the other paths"
            )));
        }
        vars.push(Variable {
            description: format!(
                "the built-in stabiliser's gain `{}` (docs/armament.md; SI units), tunable: \
                 set between steps, it acts from the current time on; start: the files' value",
                name.trim_start_matches("vehicle.armament.")
            ),
            channel: name.clone(),
            name,
            unit: String::new(),
            causality: Causality::Tunable,
            index,
            start: Some(value),
        });
    }
    let guid = guid(&manifest_text, &sim, &vars);
    Ok(Loaded {
        resources: resources.to_path_buf(),
        manifest_text,
        scenario,
        sim,
        vars,
        guid,
    })
}

/// Writes the `resources/` folder of an FMU of scenario `name` (a built-in name or a file;
/// `sc` is it loaded with `sets`): the scenario file, the files it includes, the vehicle
/// files (a built-in vehicle is embedded in the binary) and the data files a scenario file
/// names ([`data_files`]), or the built-in data files when the scenario is built in, and the
/// manifest. Files keep their layout relative to the folder
/// that holds them all. Returns the manifest.
pub fn write_resources(
    sc: &LoadedScenario,
    sets: &[String],
    params: &[String],
    dir: &Path,
) -> Result<Manifest> {
    let io = |what: &Path, e: std::io::Error| SimError::io(what.display().to_string(), e);
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let manifest = if let Some(name) = sc.doc.file.strip_prefix("builtin:") {
        let stem = name.trim_end_matches(".toml");
        let text = tankdyn_sim::files::SCENARIOS
            .iter()
            .find(|(n, _)| *n == stem)
            .map(|(_, t)| *t)
            .ok_or_else(|| SimError::input(format!("no built-in scenario `{stem}`")))?;
        let file = format!("{stem}.toml");
        std::fs::write(dir.join(&file), text).map_err(|e| io(&dir.join(&file), e))?;
        for (n, t) in tankdyn_sim::files::DATA_FILES {
            std::fs::write(dir.join(n), t).map_err(|e| io(&dir.join(n), e))?;
        }
        Manifest {
            scenario: file,
            sets: sets.to_vec(),
            params: params.to_vec(),
        }
    } else {
        let files = source_files(sc)?;
        let root = common_root(&files);
        let rel = |p: &Path| p.strip_prefix(&root).unwrap_or(p).to_path_buf();
        for f in &files {
            let to = dir.join(rel(f));
            if let Some(parent) = to.parent() {
                std::fs::create_dir_all(parent).map_err(|e| io(parent, e))?;
            }
            std::fs::copy(f, &to).map_err(|e| io(f, e))?;
        }
        let top = canonical(&sc.doc.file)?;
        Manifest {
            scenario: rel(&top).display().to_string(),
            sets: sets.to_vec(),
            params: params.to_vec(),
        }
    };
    let text = format!(
        "# The model of this FMU (written by `tankdyn fmu`): the scenario file, relative to this \
         folder, and its overrides.\n{}",
        toml::to_string(&manifest).map_err(|e| SimError::input(e.to_string()))?
    );
    std::fs::write(dir.join(MANIFEST), text).map_err(|e| io(&dir.join(MANIFEST), e))?;
    Ok(manifest)
}

fn canonical(file: &str) -> Result<PathBuf> {
    std::fs::canonicalize(file).map_err(|e| SimError::io(file.to_string(), e))
}

/// The data files the scenario names — every string under a key `file` of its specification
/// (a measured road profile, a speed or sprocket time table) and the controller FMU
/// (`armament.controller.fmu`) — as tankdyn reads them (relative to the scenario file),
/// canonical. A missing file or an absolute path (which would not travel with the FMU) is bad
/// input at its key.
fn data_files(sc: &LoadedScenario) -> Result<Vec<PathBuf>> {
    fn walk(v: &serde_json::Value, path: &str, out: &mut Vec<(String, String)>) {
        match v {
            serde_json::Value::Object(m) => {
                for (k, x) in m {
                    let p = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    match x {
                        serde_json::Value::String(name)
                            if k == "file" || p == "armament.controller.fmu" =>
                        {
                            out.push((p, name.clone()))
                        }
                        _ => walk(x, &p, out),
                    }
                }
            }
            serde_json::Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    walk(x, &format!("{path}[{i}]"), out);
                }
            }
            _ => {}
        }
    }
    let spec = serde_json::to_value(&sc.spec).map_err(|e| SimError::input(e.to_string()))?;
    let mut named = Vec::new();
    walk(&spec, "", &mut named);
    named
        .into_iter()
        .map(|(key, name)| {
            if Path::new(&name).is_absolute() {
                return Err(SimError::at(
                    &sc.doc,
                    &key,
                    format!(
                        "`{name}`: an absolute path cannot be packed into the FMU; name the \
                         file relative to the scenario file"
                    ),
                ));
            }
            let p = tankdyn_sim::files::FsResolver::path(&sc.doc.file, &name);
            std::fs::canonicalize(&p).map_err(|e| {
                SimError::at(
                    &sc.doc,
                    &key,
                    format!("{}: cannot be packed into the FMU: {e}", p.display()),
                )
            })
        })
        .collect()
}

/// Every file on disk that the scenario and its vehicle were read from (built-in ones left
/// out), and the data files it names ([`data_files`]), canonical.
fn source_files(sc: &LoadedScenario) -> Result<Vec<PathBuf>> {
    let mut names = BTreeSet::new();
    names.insert(sc.doc.file.clone());
    for o in sc
        .doc
        .origins
        .values()
        .chain(sc.vehicle.doc.origins.values())
    {
        if let Origin::File { file, .. } = o {
            names.insert(file.clone());
        }
    }
    let mut files = names
        .iter()
        .filter(|n| !n.starts_with("builtin:"))
        .map(|n| canonical(n))
        .collect::<Result<BTreeSet<_>>>()?;
    files.extend(data_files(sc)?);
    Ok(files.into_iter().collect())
}

/// The deepest folder that holds all `files`.
fn common_root(files: &[PathBuf]) -> PathBuf {
    let mut root = files[0].parent().map(Path::to_path_buf).unwrap_or_default();
    for f in files {
        while !f.starts_with(&root) {
            if !root.pop() {
                break;
            }
        }
    }
    root
}

/// Escapes text for an XML attribute.
fn xml(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            '\n' | '\r' | '\t' => o.push(' '),
            c => o.push(c),
        }
    }
    o
}

/// The `modelDescription.xml` of the FMU of `l` (FMI 2.0, co-simulation only): units, the
/// variables with causality, variability and description, the default experiment (the
/// scenario's duration at its output interval) and the model structure (every output depends
/// on every input).
pub fn model_description(l: &Loaded) -> String {
    let sim = &l.sim;
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{}" description="{}" generationTool="tankdyn {}" variableNamingConvention="flat" numberOfEventIndicators="0">"#,
        xml(&l.scenario.spec.name),
        l.guid,
        xml(&format!(
            "tankdyn {} model of scenario {} (stepped at its output interval of {} s)",
            sim.kind(),
            l.scenario.doc.file.rsplit('/').next().unwrap_or_default(),
            sim.interval()
        )),
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="false" providesDirectionalDerivative="false"/>"#
    );
    let units: BTreeSet<&str> = l
        .vars
        .iter()
        .map(|v| v.unit.as_str())
        .filter(|u| !u.is_empty())
        .collect();
    if !units.is_empty() {
        let _ = writeln!(x, "  <UnitDefinitions>");
        for u in units {
            let _ = writeln!(x, r#"    <Unit name="{}"/>"#, xml(u));
        }
        let _ = writeln!(x, "  </UnitDefinitions>");
    }
    let _ = writeln!(
        x,
        r#"  <LogCategories>
    <Category name="logStatusError" description="every call that returns fmi2Error, with the reason"/>
  </LogCategories>"#
    );
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="0" stopTime="{:?}" stepSize="{:?}"/>"#,
        sim.duration(),
        sim.interval()
    );
    let _ = writeln!(x, "  <ModelVariables>");
    for (vr, v) in l.vars.iter().enumerate() {
        let unit = if v.unit.is_empty() {
            String::new()
        } else {
            format!(r#" unit="{}""#, xml(&v.unit))
        };
        let start = v.start.unwrap_or_default();
        let (causality, tail) = match v.causality {
            Causality::Input => ("input", format!(r#"<Real{unit} start="{start:?}"/>"#)),
            Causality::Parameter => (
                r#"parameter" variability="fixed"#,
                format!(r#"<Real{unit} start="{start:?}"/>"#),
            ),
            Causality::Tunable => (
                r#"parameter" variability="tunable"#,
                format!(r#"<Real{unit} start="{start:?}"/>"#),
            ),
            Causality::Output => (
                r#"output" initial="calculated"#,
                format!(r#"<Real{unit}/>"#),
            ),
        };
        let _ = writeln!(
            x,
            r#"    <ScalarVariable name="{}" valueReference="{vr}" description="{}" causality="{causality}"{variability}>{tail}</ScalarVariable>"#,
            xml(&v.name),
            xml(&v.description),
            variability = if matches!(v.causality, Causality::Parameter | Causality::Tunable) {
                ""
            } else {
                r#" variability="continuous""#
            },
        );
    }
    let _ = writeln!(x, "  </ModelVariables>");
    let _ = writeln!(x, "  <ModelStructure>");
    for section in ["Outputs", "InitialUnknowns"] {
        let _ = writeln!(x, "    <{section}>");
        for (i, v) in l.vars.iter().enumerate() {
            if v.causality == Causality::Output {
                let _ = writeln!(x, r#"      <Unknown index="{}"/>"#, i + 1);
            }
        }
        let _ = writeln!(x, "    </{section}>");
    }
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}
