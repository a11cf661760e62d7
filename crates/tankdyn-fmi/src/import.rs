//! Importing a co-simulation FMU 2.0: [`Fmu::open`] unzips the archive into a temporary
//! folder of its own (removed when the last handle goes), reads `modelDescription.xml`
//! ([`ModelDescription`]), checks that it is FMI 2.0 with co-simulation, and opens
//! `binaries/linux64/<modelIdentifier>.so` with its FMI functions; [`Fmu::instantiate`] makes
//! an instance ([`Slave`]) that a master initialises, sets and gets Real variables of, steps
//! (`fmi2DoStep`) and, when the FMU can, snapshots ([`Slave::state`], [`Slave::set_state`]).
//!
//! Errors: [`FmuError::Bad`] for an FMU that cannot be used (no such file, not a zip, no
//! modelDescription.xml, another FMI version, no co-simulation, no binary for linux64, a
//! function missing, instantiation refused) — the user's input; [`FmuError::Call`] for a call
//! that returned `fmi2Error` or worse during a run (a failing `fmi2DoStep`), with what the FMU
//! logged. The importer's own callbacks (logger, memory) never unwind into the FMU.

use std::ffi::{CStr, CString, c_char, c_void};
use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use crate::ffi::*;
use crate::uri::file_uri;

/// Why an FMU cannot be imported or a call into it failed.
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum FmuError {
    /// The FMU cannot be used as it is (the user's input).
    #[error("{0}")]
    Bad(String),
    /// A call into the FMU returned `fmi2Error`, `fmi2Fatal` or `fmi2Discard`.
    #[error("{function} returned {status}{}", logged(.log))]
    Call {
        function: &'static str,
        status: &'static str,
        /// What the FMU sent to the logger before it returned (the last messages).
        log: Vec<String>,
    },
}

fn logged(log: &[String]) -> String {
    if log.is_empty() {
        " (the FMU logged nothing)".to_string()
    } else {
        format!("; the FMU logged: {}", log.join(" | "))
    }
}

impl FmuError {
    /// The FMU itself is unusable (not a failure of a run with it).
    pub fn is_bad_input(&self) -> bool {
        matches!(self, FmuError::Bad(_))
    }
}

fn bad(msg: impl Into<String>) -> FmuError {
    FmuError::Bad(msg.into())
}

/// One `ScalarVariable` of `modelDescription.xml`.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarVariable {
    pub name: String,
    pub value_reference: fmi2ValueReference,
    /// `parameter`, `calculatedParameter`, `input`, `output`, `local`, `independent`
    /// (default `local`).
    pub causality: String,
    /// `constant`, `fixed`, `tunable`, `discrete`, `continuous` (default `continuous`).
    pub variability: String,
    /// `Real`, `Integer`, `Boolean`, `String` or `Enumeration`.
    pub kind: String,
    pub unit: Option<String>,
    pub start: Option<String>,
}

/// What tankdyn reads of an FMU's `modelDescription.xml`.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelDescription {
    pub fmi_version: String,
    pub model_name: String,
    pub guid: String,
    /// `CoSimulation/@modelIdentifier`: the binary's name.
    pub model_identifier: String,
    pub can_get_and_set_fmu_state: bool,
    pub can_handle_variable_communication_step_size: bool,
    pub variables: Vec<ScalarVariable>,
}

fn flag(node: roxmltree::Node, name: &str) -> bool {
    node.attribute(name) == Some("true")
}

impl ModelDescription {
    /// Reads the text of a `modelDescription.xml`: FMI 2.0 with a `CoSimulation` element, or
    /// an error that says what it is instead.
    pub fn parse(text: &str) -> Result<Self, FmuError> {
        let doc = roxmltree::Document::parse(text)
            .map_err(|e| bad(format!("modelDescription.xml is not well-formed XML: {e}")))?;
        let root = doc.root_element();
        if root.tag_name().name() != "fmiModelDescription" {
            return Err(bad(format!(
                "modelDescription.xml has the root element <{}>, not <fmiModelDescription>",
                root.tag_name().name()
            )));
        }
        let version = root.attribute("fmiVersion").unwrap_or("").to_string();
        if version != "2.0" && !version.starts_with("2.0.") {
            return Err(bad(format!(
                "it is an FMI {} FMU (modelDescription.xml: fmiVersion=\"{version}\"); tankdyn \
                 imports FMI 2.0 co-simulation FMUs",
                if version.is_empty() {
                    "(no version)"
                } else {
                    &version
                }
            )));
        }
        let child = |name: &str| root.children().find(|n| n.has_tag_name(name));
        let Some(cs) = child("CoSimulation") else {
            let what = if child("ModelExchange").is_some() {
                "a model-exchange FMU only (no <CoSimulation> element)"
            } else {
                "neither co-simulation nor model exchange"
            };
            return Err(bad(format!(
                "it is {what}: tankdyn imports co-simulation FMUs, which carry their own solver"
            )));
        };
        let model_identifier = cs
            .attribute("modelIdentifier")
            .filter(|s| !s.is_empty())
            .ok_or_else(|| bad("<CoSimulation> has no modelIdentifier"))?
            .to_string();
        let mut variables = Vec::new();
        if let Some(mv) = child("ModelVariables") {
            for v in mv.children().filter(|n| n.has_tag_name("ScalarVariable")) {
                let name = v.attribute("name").unwrap_or("").to_string();
                let vr = v
                    .attribute("valueReference")
                    .and_then(|s| s.trim().parse::<fmi2ValueReference>().ok())
                    .ok_or_else(|| bad(format!("variable `{name}` has no valid valueReference")))?;
                let ty = v.children().find(|n| n.is_element());
                variables.push(ScalarVariable {
                    name,
                    value_reference: vr,
                    causality: v.attribute("causality").unwrap_or("local").to_string(),
                    variability: v
                        .attribute("variability")
                        .unwrap_or("continuous")
                        .to_string(),
                    kind: ty
                        .map(|t| t.tag_name().name().to_string())
                        .unwrap_or_default(),
                    unit: ty.and_then(|t| t.attribute("unit")).map(str::to_string),
                    start: ty.and_then(|t| t.attribute("start")).map(str::to_string),
                });
            }
        }
        Ok(Self {
            fmi_version: version,
            model_name: root.attribute("modelName").unwrap_or("").to_string(),
            guid: root.attribute("guid").unwrap_or("").to_string(),
            model_identifier,
            can_get_and_set_fmu_state: flag(cs, "canGetAndSetFMUstate"),
            can_handle_variable_communication_step_size: flag(
                cs,
                "canHandleVariableCommunicationStepSize",
            ),
            variables,
        })
    }

    /// The variable called `name`.
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.variables.iter().find(|v| v.name == name)
    }
}

/// The FMI functions of a binary.
#[derive(Clone, Copy)]
struct Functions {
    instantiate: fmi2InstantiateTYPE,
    free_instance: fmi2FreeInstanceTYPE,
    setup_experiment: fmi2SetupExperimentTYPE,
    enter_initialization_mode: fmi2EnterInitializationModeTYPE,
    exit_initialization_mode: fmi2ExitInitializationModeTYPE,
    terminate: fmi2TerminateTYPE,
    get_real: fmi2GetRealTYPE,
    set_real: fmi2SetRealTYPE,
    do_step: fmi2DoStepTYPE,
    /// Only when the FMU says it can get and set its state.
    get_fmu_state: Option<fmi2GetFMUstateTYPE>,
    set_fmu_state: Option<fmi2SetFMUstateTYPE>,
    free_fmu_state: Option<fmi2FreeFMUstateTYPE>,
}

/// An unpacked co-simulation FMU 2.0 with its binary open. Shared (`Arc`) by its instances;
/// the temporary folder is removed when the last one goes.
pub struct Fmu {
    pub description: ModelDescription,
    /// The unpacked FMU (a temporary folder of this process).
    pub dir: PathBuf,
    fns: Functions,
    _lib: libloading::Library,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("model_name", &self.description.model_name)
            .field("dir", &self.dir)
            .finish()
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// A new empty folder under the system's temporary folder.
fn temp_folder() -> Result<PathBuf, FmuError> {
    static COUNT: AtomicU64 = AtomicU64::new(0);
    let base = std::env::temp_dir();
    for _ in 0..100 {
        let n = COUNT.fetch_add(1, Ordering::Relaxed);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.subsec_nanos())
            .unwrap_or(0);
        let d = base.join(format!("tankdyn-fmu-{}-{n}-{nanos}", std::process::id()));
        match std::fs::create_dir(&d) {
            Ok(()) => return Ok(d),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => {
                return Err(bad(format!(
                    "cannot make a temporary folder in {}: {e}",
                    base.display()
                )));
            }
        }
    }
    Err(bad("cannot make a temporary folder to unpack the FMU"))
}

/// Unzips `file` into `dir` (entries with a path leaving the folder are refused).
fn unzip(file: &Path, dir: &Path) -> Result<(), FmuError> {
    let f = std::fs::File::open(file).map_err(|e| bad(format!("cannot open: {e}")))?;
    let mut z = zip::ZipArchive::new(f)
        .map_err(|e| bad(format!("is not an FMU (an FMU is a zip archive): {e}")))?;
    for i in 0..z.len() {
        let mut e = z
            .by_index(i)
            .map_err(|e| bad(format!("cannot read entry {i} of the archive: {e}")))?;
        let Some(rel) = e.enclosed_name() else {
            return Err(bad(format!(
                "archive entry `{}` leaves the FMU's folder",
                e.name()
            )));
        };
        let to = dir.join(rel);
        if e.is_dir() {
            std::fs::create_dir_all(&to).map_err(|x| bad(format!("unpacking: {x}")))?;
            continue;
        }
        if let Some(p) = to.parent() {
            std::fs::create_dir_all(p).map_err(|x| bad(format!("unpacking: {x}")))?;
        }
        let mut bytes = Vec::with_capacity(e.size() as usize);
        e.read_to_end(&mut bytes)
            .map_err(|x| bad(format!("cannot unpack `{}`: {x}", e.name())))?;
        std::fs::write(&to, bytes).map_err(|x| bad(format!("unpacking: {x}")))?;
    }
    Ok(())
}

impl Fmu {
    /// Unpacks and opens the FMU `file` (see the module documentation).
    pub fn open(file: &Path) -> Result<Arc<Self>, FmuError> {
        if !file.is_file() {
            return Err(bad("no such file"));
        }
        let dir = temp_folder()?;
        // Removed again on every error below.
        let cleanup = |e: FmuError| {
            let _ = std::fs::remove_dir_all(&dir);
            e
        };
        unzip(file, &dir).map_err(cleanup)?;
        let text = std::fs::read_to_string(dir.join("modelDescription.xml"))
            .map_err(|e| cleanup(bad(format!("has no readable modelDescription.xml: {e}"))))?;
        let description = ModelDescription::parse(&text).map_err(cleanup)?;
        let bin = dir
            .join("binaries")
            .join("linux64")
            .join(format!("{}.so", description.model_identifier));
        if !bin.is_file() {
            let mut found = Vec::new();
            if let Ok(rd) = std::fs::read_dir(dir.join("binaries")) {
                for p in rd.flatten() {
                    if let Ok(files) = std::fs::read_dir(p.path()) {
                        for f in files.flatten() {
                            if let Ok(rel) = f.path().strip_prefix(&dir) {
                                found.push(rel.display().to_string());
                            }
                        }
                    }
                }
            }
            found.sort();
            return Err(cleanup(bad(format!(
                "has no binary for this platform: binaries/linux64/{}.so is missing (it has {})",
                description.model_identifier,
                if found.is_empty() {
                    "no binaries".to_string()
                } else {
                    found.join(", ")
                }
            ))));
        }
        // SAFETY: loading a shared object runs its initialisers; an FMU's binary is code the
        // user chose to run, as any plug-in.
        let lib = unsafe { libloading::Library::new(&bin) }.map_err(|e| {
            cleanup(bad(format!(
                "binaries/linux64/{}.so cannot be loaded: {e}",
                description.model_identifier
            )))
        })?;
        let fns = Self::functions(&lib, &description).map_err(cleanup)?;
        Ok(Arc::new(Self {
            description,
            dir,
            fns,
            _lib: lib,
        }))
    }

    fn functions(lib: &libloading::Library, md: &ModelDescription) -> Result<Functions, FmuError> {
        fn sym<T: Copy>(lib: &libloading::Library, name: &str) -> Result<T, FmuError> {
            let c = format!("{name}\0");
            // SAFETY: T is the function type of `name` in the FMI 2.0 standard (ffi.rs); the
            // pointer is used only while the library is open (it lives in the same `Fmu`).
            unsafe { lib.get::<T>(c.as_bytes()) }
                .map(|s| *s)
                .map_err(|e| bad(format!("its binary has no function {name}: {e}")))
        }
        let version: fmi2GetVersionTYPE = sym(lib, "fmi2GetVersion")?;
        // SAFETY: fmi2GetVersion returns a static C string.
        let v = unsafe {
            let p = version();
            if p.is_null() {
                String::new()
            } else {
                CStr::from_ptr(p).to_string_lossy().into_owned()
            }
        };
        if v != "2.0" && !v.starts_with("2.0.") {
            return Err(bad(format!(
                "its binary is of FMI version `{v}` (fmi2GetVersion), not 2.0"
            )));
        }
        let state = md.can_get_and_set_fmu_state;
        Ok(Functions {
            instantiate: sym(lib, "fmi2Instantiate")?,
            free_instance: sym(lib, "fmi2FreeInstance")?,
            setup_experiment: sym(lib, "fmi2SetupExperiment")?,
            enter_initialization_mode: sym(lib, "fmi2EnterInitializationMode")?,
            exit_initialization_mode: sym(lib, "fmi2ExitInitializationMode")?,
            terminate: sym(lib, "fmi2Terminate")?,
            get_real: sym(lib, "fmi2GetReal")?,
            set_real: sym(lib, "fmi2SetReal")?,
            do_step: sym(lib, "fmi2DoStep")?,
            get_fmu_state: if state {
                Some(sym(lib, "fmi2GetFMUstate")?)
            } else {
                None
            },
            set_fmu_state: if state {
                Some(sym(lib, "fmi2SetFMUstate")?)
            } else {
                None
            },
            free_fmu_state: if state {
                Some(sym(lib, "fmi2FreeFMUstate")?)
            } else {
                None
            },
        })
    }

    /// A new co-simulation instance (`fmi2Instantiate` with the FMU's GUID and its
    /// `resources/` folder), not yet initialised.
    pub fn instantiate(self: &Arc<Self>, name: &str) -> Result<Slave, FmuError> {
        let log = Box::new(LogSink::default());
        let callbacks = Box::new(fmi2CallbackFunctions {
            // SAFETY: see `logger`: called with the FMI logger's arguments; it reads the first
            // variadic argument only when the format's first conversion is `%s`.
            logger: Some(unsafe {
                std::mem::transmute::<
                    unsafe extern "C" fn(
                        *mut c_void,
                        fmi2String,
                        fmi2Status,
                        fmi2String,
                        fmi2String,
                        *const c_char,
                    ),
                    unsafe extern "C" fn(
                        *mut c_void,
                        fmi2String,
                        fmi2Status,
                        fmi2String,
                        fmi2String,
                        ...
                    ),
                >(logger)
            }),
            allocate_memory: Some(allocate),
            free_memory: Some(free_memory),
            step_finished: None,
            component_environment: &*log as *const LogSink as *mut c_void,
        });
        let cname = CString::new(name.replace('\0', " ")).unwrap_or_default();
        let guid = CString::new(self.description.guid.as_str())
            .map_err(|_| bad("the GUID holds a NUL byte"))?;
        let uri = CString::new(file_uri(&self.dir.join("resources")))
            .map_err(|_| bad("the FMU's folder holds a NUL byte"))?;
        // SAFETY: arguments as fmi2Instantiate takes them; `callbacks` and `log` stay at their
        // addresses (boxed) until the instance is freed.
        let c = unsafe {
            (self.fns.instantiate)(
                cname.as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                uri.as_ptr(),
                &*callbacks,
                FMI2_FALSE,
                FMI2_FALSE,
            )
        };
        if c.is_null() {
            return Err(bad(format!(
                "fmi2Instantiate refused to make an instance{}",
                logged(&log.take())
            )));
        }
        Ok(Slave {
            inner: Arc::new(Mutex::new(Component {
                fmu: Arc::clone(self),
                c,
                log,
                _callbacks: callbacks,
                initialized: false,
            })),
        })
    }
}

/// Messages an instance sent to the logger (the last few).
#[derive(Default)]
struct LogSink {
    messages: Mutex<Vec<String>>,
}

impl LogSink {
    const KEEP: usize = 20;

    fn push(&self, m: String) {
        let mut v = self.messages.lock().unwrap_or_else(|p| p.into_inner());
        if v.len() == Self::KEEP {
            v.remove(0);
        }
        v.push(m);
    }

    fn take(&self) -> Vec<String> {
        std::mem::take(&mut *self.messages.lock().unwrap_or_else(|p| p.into_inner()))
    }
}

/// Whether the first conversion of a printf format is `%s` (`%%` is no conversion).
fn first_conversion_is_s(f: &[u8]) -> bool {
    let mut i = 0;
    while i < f.len() {
        if f[i] == b'%' {
            if f.get(i + 1) == Some(&b'%') {
                i += 2;
                continue;
            }
            return f.get(i + 1) == Some(&b's');
        }
        i += 1;
    }
    false
}

/// The FMI logger, with the first variadic argument as a sixth parameter: on the C calling
/// conventions of linux64 (x86-64 System V, AArch64) a pointer passed as the first variadic
/// argument arrives where a sixth pointer parameter is read (stable Rust cannot define a
/// variadic function). It is read only when the format's first conversion is `%s` (then the
/// caller passed a string there); any other format is kept as written.
unsafe extern "C" fn logger(
    env: *mut c_void,
    _instance: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    message: fmi2String,
    arg: *const c_char,
) {
    let _ = std::panic::catch_unwind(|| {
        if env.is_null() || message.is_null() {
            return;
        }
        // SAFETY: env is the LogSink given at instantiation; the strings are C strings of the
        // caller.
        let sink = unsafe { &*(env as *const LogSink) };
        let fmt = unsafe { CStr::from_ptr(message) }.to_bytes();
        let text = if first_conversion_is_s(fmt) && !arg.is_null() {
            let a = unsafe { CStr::from_ptr(arg) }.to_string_lossy();
            let f = String::from_utf8_lossy(fmt);
            f.replacen("%s", &a, 1).replace("%%", "%")
        } else {
            String::from_utf8_lossy(fmt).into_owned()
        };
        let cat = if category.is_null() {
            String::new()
        } else {
            unsafe { CStr::from_ptr(category) }
                .to_string_lossy()
                .into_owned()
        };
        sink.push(format!("[{} {cat}] {text}", status_name(status)));
    });
}

unsafe extern "C" {
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}

unsafe extern "C" fn allocate(n: usize, size: usize) -> *mut c_void {
    // SAFETY: the C library's calloc.
    unsafe { calloc(n, size) }
}

unsafe extern "C" fn free_memory(p: *mut c_void) {
    // SAFETY: p came from `allocate` (calloc) or is null.
    unsafe { free(p) }
}

/// One instance: the component pointer with the callbacks it was given. Freed (terminated
/// first when initialised) when the last [`Slave`] or [`SlaveState`] of it goes.
struct Component {
    fmu: Arc<Fmu>,
    c: fmi2Component,
    log: Box<LogSink>,
    _callbacks: Box<fmi2CallbackFunctions>,
    initialized: bool,
}

// SAFETY: the component is used only behind the Mutex (one call at a time, from whichever
// thread holds it), as FMI 2.0 allows for an instance.
unsafe impl Send for Component {}

impl Drop for Component {
    fn drop(&mut self) {
        // SAFETY: the component is live; nothing else refers to it any more.
        unsafe {
            if self.initialized {
                (self.fmu.fns.terminate)(self.c);
            }
            (self.fmu.fns.free_instance)(self.c);
        }
    }
}

impl Component {
    fn check(&self, function: &'static str, s: fmi2Status) -> Result<(), FmuError> {
        if s == FMI2_OK || s == FMI2_WARNING {
            return Ok(());
        }
        Err(FmuError::Call {
            function,
            status: status_name(s),
            log: self.log.take(),
        })
    }
}

/// A co-simulation instance of an [`Fmu`] (see the module documentation). `Send`.
pub struct Slave {
    inner: Arc<Mutex<Component>>,
}

/// A state of a [`Slave`] (`fmi2GetFMUstate`); a clone shares it. Freed
/// (`fmi2FreeFMUstate`) when the last clone goes.
#[derive(Clone)]
pub struct SlaveState {
    inner: Arc<StateInner>,
}

struct StateInner {
    comp: Arc<Mutex<Component>>,
    ptr: fmi2FMUstate,
}

// SAFETY: the state is only handed to its own instance's functions, behind its Mutex.
unsafe impl Send for StateInner {}
unsafe impl Sync for StateInner {}

impl Drop for StateInner {
    fn drop(&mut self) {
        let comp = lock(&self.comp);
        if let Some(f) = comp.fmu.fns.free_fmu_state {
            let mut p = self.ptr;
            // SAFETY: the state belongs to this live instance.
            unsafe { f(comp.c, &mut p) };
        }
    }
}

fn lock(m: &Mutex<Component>) -> MutexGuard<'_, Component> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

impl Slave {
    /// The FMU this is an instance of.
    pub fn fmu(&self) -> Arc<Fmu> {
        Arc::clone(&lock(&self.inner).fmu)
    }

    /// `fmi2SetupExperiment` (no tolerance, start time `start` [s], no stop time), then
    /// `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    pub fn initialize(&mut self, start: f64) -> Result<(), FmuError> {
        let mut comp = lock(&self.inner);
        let (f, c) = (comp.fmu.fns, comp.c);
        // SAFETY: a live instance, called in the order of the FMI 2.0 state machine.
        unsafe {
            comp.check(
                "fmi2SetupExperiment",
                (f.setup_experiment)(c, FMI2_FALSE, 0.0, start, FMI2_FALSE, 0.0),
            )?;
            comp.check(
                "fmi2EnterInitializationMode",
                (f.enter_initialization_mode)(c),
            )?;
            comp.check(
                "fmi2ExitInitializationMode",
                (f.exit_initialization_mode)(c),
            )?;
        }
        comp.initialized = true;
        Ok(())
    }

    /// `fmi2SetReal` of the variables `vr` (no allocation).
    pub fn set_real(&mut self, vr: &[fmi2ValueReference], v: &[f64]) -> Result<(), FmuError> {
        assert_eq!(vr.len(), v.len());
        let comp = lock(&self.inner);
        // SAFETY: arrays of the length passed.
        let s = unsafe { (comp.fmu.fns.set_real)(comp.c, vr.as_ptr(), vr.len(), v.as_ptr()) };
        comp.check("fmi2SetReal", s)
    }

    /// `fmi2GetReal` of the variables `vr` into `v` (no allocation).
    pub fn get_real(&mut self, vr: &[fmi2ValueReference], v: &mut [f64]) -> Result<(), FmuError> {
        assert_eq!(vr.len(), v.len());
        let comp = lock(&self.inner);
        // SAFETY: arrays of the length passed.
        let s = unsafe { (comp.fmu.fns.get_real)(comp.c, vr.as_ptr(), vr.len(), v.as_mut_ptr()) };
        comp.check("fmi2GetReal", s)
    }

    /// `fmi2DoStep(t, h, fmi2True)`: from communication point `t` [s] by `h` [s].
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmuError> {
        let comp = lock(&self.inner);
        // SAFETY: a live, initialised instance.
        let s = unsafe { (comp.fmu.fns.do_step)(comp.c, t, h, FMI2_TRUE) };
        comp.check("fmi2DoStep", s)
    }

    /// The instance's state now (`fmi2GetFMUstate`); an error when the FMU cannot get and set
    /// its state.
    pub fn state(&self) -> Result<SlaveState, FmuError> {
        let comp = lock(&self.inner);
        let Some(get) = comp.fmu.fns.get_fmu_state else {
            return Err(bad(
                "the FMU cannot get and set its state (its canGetAndSetFMUstate is not true)",
            ));
        };
        let mut p: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: a live instance; p is null, so the FMU makes a new state.
        let s = unsafe { get(comp.c, &mut p) };
        comp.check("fmi2GetFMUstate", s)?;
        drop(comp);
        Ok(SlaveState {
            inner: Arc::new(StateInner {
                comp: Arc::clone(&self.inner),
                ptr: p,
            }),
        })
    }

    /// Puts the instance back to `state`, taken from this instance.
    pub fn set_state(&mut self, state: &SlaveState) -> Result<(), FmuError> {
        if !Arc::ptr_eq(&state.inner.comp, &self.inner) {
            return Err(bad("the FMU state is of another instance"));
        }
        let comp = lock(&self.inner);
        let Some(set) = comp.fmu.fns.set_fmu_state else {
            return Err(bad(
                "the FMU cannot get and set its state (its canGetAndSetFMUstate is not true)",
            ));
        };
        // SAFETY: the state belongs to this live instance.
        let s = unsafe { set(comp.c, state.inner.ptr) };
        comp.check("fmi2SetFMUstate", s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_conversion_is_found() {
        assert!(first_conversion_is_s(b"%s"));
        assert!(first_conversion_is_s(b"100%% sure: %s"));
        assert!(!first_conversion_is_s(b"%d %s"));
        assert!(!first_conversion_is_s(b"no conversion"));
        assert!(!first_conversion_is_s(b"%%s"));
    }

    fn md(cs: &str, version: &str) -> String {
        format!(
            r#"<?xml version="1.0"?><fmiModelDescription fmiVersion="{version}" modelName="m" guid="g">{cs}<ModelVariables><ScalarVariable name="x" valueReference="3" causality="input"><Real start="1.5"/></ScalarVariable></ModelVariables></fmiModelDescription>"#
        )
    }

    #[test]
    fn a_model_description_is_read_and_other_kinds_are_named() {
        let m = ModelDescription::parse(&md(
            r#"<CoSimulation modelIdentifier="law" canGetAndSetFMUstate="true"/>"#,
            "2.0",
        ))
        .unwrap();
        assert_eq!(m.model_identifier, "law");
        assert!(m.can_get_and_set_fmu_state);
        let x = m.variable("x").unwrap();
        assert_eq!(
            (x.value_reference, x.causality.as_str(), x.kind.as_str()),
            (3, "input", "Real")
        );
        assert_eq!(x.start.as_deref(), Some("1.5"));
        let e = ModelDescription::parse(&md(r#"<ModelExchange modelIdentifier="law"/>"#, "2.0"))
            .unwrap_err();
        assert!(e.to_string().contains("model-exchange FMU only"), "{e}");
        let e = ModelDescription::parse(&md(r#"<CoSimulation modelIdentifier="law"/>"#, "3.0"))
            .unwrap_err();
        assert!(e.to_string().contains("FMI 3.0 FMU"), "{e}");
        assert!(e.is_bad_input());
    }
}
