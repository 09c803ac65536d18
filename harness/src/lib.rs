//! The project's one test harness (issue 17): it loads the REAL packaged FMUs
//! (`target/fmu/*.fmu`) and drives them through their C ABI only, as a master would.
//! - [`load_archive`] is the one FMU loader of the tests, the benchmark
//!   (benches/fmu_step) and the examples (examples/leak_cycles.rs, which
//!   `scripts/leak-check` runs under valgrind);
//! - [`fmus`] is every FMU `scripts/build-fmus` builds ([`catalogue`]: the paper's three,
//!   then each robot of robots/robots.txt's controller and plant), each with its [`Kind`]
//!   and its variables read from its `modelDescription.xml`; what the suites need to
//!   treat an FMU differently (its resources, no parameter, no discard) is here, said
//!   once ([`Fmu`]'s methods). [`fmus`] builds the FMUs first if they are stale
//!   ([`fresh::ensure_fmus_built`]; `AJFMU_FMUS_FRESH=1` skips that);
//! - [`Instance`] is one instance with a recording logger, [`ClosedLoop`] the tests'
//!   closed-loop master (a controller and a plant coupled by variable names);
//!   [`bench`] drives FMUs with the least overhead, for the benchmark and the cost
//!   examples.
//!
//! Nothing here links the models' Rust code: the library crate is used for the FMI
//! bindings and the paper FMUs' value-reference constants only.

#![allow(non_snake_case, clippy::missing_safety_doc)]
// The FMU state pointers the instance methods pass on are the FMU's to check (it compares
// them against its own live list, never dereferencing a foreign one): passing any pointer
// is what the suites test.
#![allow(clippy::not_unsafe_ptr_arg_deref)]

use std::ffi::{c_char, c_void, CStr, CString};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

pub mod bench;
pub mod fresh;

pub use adaptive_jacobian_fmu::fmi2::abi::sys;
use adaptive_jacobian_fmu::fmi2::variables::{BaseType, Causality};
pub use adaptive_jacobian_fmu::models::controller::{self, Controller};
pub use adaptive_jacobian_fmu::models::plant::{self, Plant};
use libloading::Library;
use sys::{
    fmi2CallbackFunctions, fmi2Component, fmi2ComponentEnvironment, fmi2FMUstate, fmi2Status,
    fmi2String,
};

/// `fmi2Status` values.
pub const OK: u32 = sys::fmi2Status_fmi2OK;
pub const WARNING: u32 = sys::fmi2Status_fmi2Warning;
pub const DISCARD: u32 = sys::fmi2Status_fmi2Discard;
pub const ERROR: u32 = sys::fmi2Status_fmi2Error;
pub const FATAL: u32 = sys::fmi2Status_fmi2Fatal;
pub const PENDING: u32 = sys::fmi2Status_fmi2Pending;
/// `fmi2StatusKind` values.
pub const DO_STEP_STATUS: u32 = sys::fmi2StatusKind_fmi2DoStepStatus;
pub const PENDING_STATUS: u32 = sys::fmi2StatusKind_fmi2PendingStatus;
pub const LAST_SUCCESSFUL_TIME: u32 = sys::fmi2StatusKind_fmi2LastSuccessfulTime;
pub const TERMINATED: u32 = sys::fmi2StatusKind_fmi2Terminated;
pub const CO_SIMULATION: u32 = sys::fmi2Type_fmi2CoSimulation;
pub const MODEL_EXCHANGE: u32 = sys::fmi2Type_fmi2ModelExchange;

/// Name of an `fmi2Status`, for messages.
pub fn status_name(s: u32) -> &'static str {
    match s {
        OK => "fmi2OK",
        WARNING => "fmi2Warning",
        DISCARD => "fmi2Discard",
        ERROR => "fmi2Error",
        FATAL => "fmi2Fatal",
        PENDING => "fmi2Pending",
        _ => "<not an fmi2Status>",
    }
}

/// `Option<fn>` (the bindings' `fmi2XxxTYPE`) -> `fn`.
pub trait NonNull {
    type Fn: Copy;
}
impl<F: Copy> NonNull for Option<F> {
    type Fn = F;
}

/// `api!(sys, "FMI x.y"; name: TYPE, ...)`: the struct `Api` of the functions `name`, of
/// the bindings' types `sys::TYPE` (fmi2FunctionTypes.h, fmi3FunctionTypes.h through
/// `fmi-sys`), and `API_FUNCTIONS`, their C names. One macro for both versions (the FMI 3
/// loader, [`fmi3`], invokes it in its module).
macro_rules! api {
    ($sys:ident, $version:literal; $($name:ident: $ty:ident),* $(,)?) => {
        #[doc = concat!("Every function of the ", $version, " common and Co-Simulation API, ")]
        #[doc = "resolved eagerly from the FMU's shared library (a missing symbol fails the load)."]
        pub struct Api {
            $(pub $name: <$sys::$ty as $crate::NonNull>::Fn,)*
        }
        /// The C names of the functions in [`Api`].
        pub const API_FUNCTIONS: &[&str] = &[$(stringify!($name)),*];
        impl Api {
            /// # Safety
            #[doc = concat!("`lib` must be an ", $version, " FMU's shared library.")]
            pub(crate) unsafe fn load(lib: &libloading::Library) -> Api {
                Api {
                    $($name: {
                        let symbol = concat!(stringify!($name), "\0");
                        // SAFETY: the symbol has the standard's type (the bindings').
                        let f: $sys::$ty = unsafe {
                            *lib.get::<$sys::$ty>(symbol.as_bytes()).unwrap_or_else(|e| {
                                panic!("{} is not exported: {e}", stringify!($name))
                            })
                        };
                        f.expect(stringify!($name))
                    },)*
                }
            }
        }
    };
}

pub mod fmi3;

api! {
    sys, "FMI 2.0";
    fmi2GetTypesPlatform: fmi2GetTypesPlatformTYPE,
    fmi2GetVersion: fmi2GetVersionTYPE,
    fmi2SetDebugLogging: fmi2SetDebugLoggingTYPE,
    fmi2Instantiate: fmi2InstantiateTYPE,
    fmi2FreeInstance: fmi2FreeInstanceTYPE,
    fmi2SetupExperiment: fmi2SetupExperimentTYPE,
    fmi2EnterInitializationMode: fmi2EnterInitializationModeTYPE,
    fmi2ExitInitializationMode: fmi2ExitInitializationModeTYPE,
    fmi2Terminate: fmi2TerminateTYPE,
    fmi2Reset: fmi2ResetTYPE,
    fmi2GetReal: fmi2GetRealTYPE,
    fmi2GetInteger: fmi2GetIntegerTYPE,
    fmi2GetBoolean: fmi2GetBooleanTYPE,
    fmi2GetString: fmi2GetStringTYPE,
    fmi2SetReal: fmi2SetRealTYPE,
    fmi2SetInteger: fmi2SetIntegerTYPE,
    fmi2SetBoolean: fmi2SetBooleanTYPE,
    fmi2SetString: fmi2SetStringTYPE,
    fmi2GetFMUstate: fmi2GetFMUstateTYPE,
    fmi2SetFMUstate: fmi2SetFMUstateTYPE,
    fmi2FreeFMUstate: fmi2FreeFMUstateTYPE,
    fmi2SerializedFMUstateSize: fmi2SerializedFMUstateSizeTYPE,
    fmi2SerializeFMUstate: fmi2SerializeFMUstateTYPE,
    fmi2DeSerializeFMUstate: fmi2DeSerializeFMUstateTYPE,
    fmi2GetDirectionalDerivative: fmi2GetDirectionalDerivativeTYPE,
    fmi2SetRealInputDerivatives: fmi2SetRealInputDerivativesTYPE,
    fmi2GetRealOutputDerivatives: fmi2GetRealOutputDerivativesTYPE,
    fmi2DoStep: fmi2DoStepTYPE,
    fmi2CancelStep: fmi2CancelStepTYPE,
    fmi2GetStatus: fmi2GetStatusTYPE,
    fmi2GetRealStatus: fmi2GetRealStatusTYPE,
    fmi2GetIntegerStatus: fmi2GetIntegerStatusTYPE,
    fmi2GetBooleanStatus: fmi2GetBooleanStatusTYPE,
    fmi2GetStringStatus: fmi2GetStringStatusTYPE,
}

/// What an FMU is, for the suites: what it is for decides which of its variables the
/// suites use as "an input", "an output" and "a parameter with a design rule".
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kind {
    /// A controller (the paper's, or one generated from a URDF): inputs theta..., output u.
    Controller,
    /// A plant: input u, outputs theta, theta_dot, x, x_dot, tau.
    Plant,
    /// NullController: the controller's interface, no parameters, u = 0 whatever the
    /// inputs (the floor of the step benchmark). It checks nothing, so it never fails a
    /// step and never reaches the Error state (see [`Fmu::invalid_parameter`]).
    Null,
}

impl Kind {
    /// The Real input vector the suites probe: theta of a controller, u of a plant
    /// (FMI 2: its first scalar `theta[1]`; FMI 3: the array).
    pub fn probe_input_name(self) -> &'static str {
        match self {
            Kind::Controller | Kind::Null => "theta",
            Kind::Plant => "u",
        }
    }

    /// The Real output vector the suites probe: u of a controller, theta of a plant.
    pub fn probe_output_name(self) -> &'static str {
        match self {
            Kind::Controller | Kind::Null => "u",
            Kind::Plant => "theta",
        }
    }

    /// A fixed scalar Real parameter with a design rule and a value that breaks it
    /// (exit of initialization then fails): alpha > 0 of a controller, max_substep > 0
    /// of a plant; None for NullController (no parameters, so nothing a master does
    /// puts it in the Error state).
    pub fn invalid_parameter_rule(self) -> Option<(&'static str, f64)> {
        match self {
            Kind::Controller => Some(("alpha", -1.0)),
            Kind::Plant => Some(("max_substep", 0.0)),
            Kind::Null => None,
        }
    }

    /// Whether a non-finite input makes a step return Discard: every FMU but
    /// NullController, which reads no input.
    pub fn discards_non_finite_inputs(self) -> bool {
        self != Kind::Null
    }

    /// The modelIdentifier of another FMU of the project (its token, instances and FMU
    /// states must be refused): the partner of the same loop, the paper controller for
    /// NullController.
    pub fn other_identifier(self, robot: Option<&str>) -> String {
        match (self, robot) {
            (Kind::Controller, None) => Plant::MODEL_IDENTIFIER.to_string(),
            (Kind::Plant, None) | (Kind::Null, _) => Controller::MODEL_IDENTIFIER.to_string(),
            (Kind::Controller, Some(r)) => format!("{r}Plant"),
            (Kind::Plant, Some(r)) => format!("{r}Controller"),
        }
    }
}

/// One `<ScalarVariable>` of a packaged `modelDescription.xml`.
#[derive(Clone, Debug)]
pub struct Scalar {
    pub name: String,
    pub vr: u32,
    pub base: BaseType,
    pub causality: Causality,
    /// The `start` attribute, if any (an Enumeration's as its integer value).
    pub start: Option<f64>,
    /// The `variability` attribute ("continuous" if absent, as the standard says).
    pub variability: String,
    /// The number n of items of a choice (an Enumeration, or an Integer of min 1 and
    /// max n): its valid values are 1..=n; None otherwise.
    pub items: Option<i32>,
}

/// The scalars of a model description (panics with a message if it is not well formed).
pub fn parse_scalars(model_description: &str) -> Vec<Scalar> {
    let doc = roxmltree::Document::parse(model_description).expect("well-formed XML");
    let mut out = Vec::new();
    for v in doc
        .descendants()
        .filter(|n| n.has_tag_name("ScalarVariable"))
    {
        let name = v.attribute("name").expect("name").to_string();
        let vr = v
            .attribute("valueReference")
            .and_then(|s| s.parse().ok())
            .expect("valueReference");
        let causality = match v.attribute("causality").unwrap_or("local") {
            "input" => Causality::Input,
            "output" => Causality::Output,
            "parameter" => Causality::Parameter,
            "local" => Causality::Local,
            other => panic!("{name}: causality {other} is not used by the project's FMUs"),
        };
        let ty = v
            .children()
            .find(|n| n.is_element())
            .expect("a type element");
        let base = match ty.tag_name().name() {
            "Real" => BaseType::Real,
            "Integer" | "Enumeration" => BaseType::Integer,
            "Boolean" => BaseType::Boolean,
            other => panic!("{name}: type {other} is not used by the project's FMUs"),
        };
        // The project declares its choices (law, kt_source, ...) as Integers with
        // min = 1 and max = the number of items (src/fmi2/variables.rs `Choice`).
        let items = match ty.tag_name().name() {
            "Enumeration" => {
                let declared = ty.attribute("declaredType").expect("declaredType");
                Some(
                    doc.descendants()
                        .find(|n| {
                            n.has_tag_name("SimpleType") && n.attribute("name") == Some(declared)
                        })
                        .unwrap_or_else(|| panic!("{name}: no SimpleType {declared}"))
                        .descendants()
                        .filter(|n| n.has_tag_name("Item"))
                        .count() as i32,
                )
            }
            "Integer" if ty.attribute("min") == Some("1") => {
                ty.attribute("max").and_then(|m| m.parse().ok())
            }
            _ => None,
        };
        let variability = v
            .attribute("variability")
            .unwrap_or("continuous")
            .to_string();
        let start = ty.attribute("start").map(|s| match s {
            "true" => 1.0,
            "false" => 0.0,
            _ => s.parse().unwrap_or_else(|_| panic!("{name}: start {s:?}")),
        });
        out.push(Scalar {
            name,
            vr,
            base,
            causality,
            start,
            variability,
            items,
        });
    }
    out
}

/// One packaged FMU, unpacked and loaded (once per process).
pub struct Fmu {
    pub kind: Kind,
    /// The robot of robots/robots.txt it was generated from; None for the paper's FMUs.
    pub robot: Option<String>,
    pub identifier: String,
    /// The `guid` attribute of the packaged `modelDescription.xml`.
    pub guid: CString,
    pub model_description: String,
    pub api: Api,
    /// Every scalar of the packaged `modelDescription.xml`, in document order.
    pub variables: Vec<Scalar>,
    /// The fmuResourceLocation the harness passes to fmi2Instantiate: NULL for the paper's
    /// FMUs (they have no `resources/`), the `file://` URI of the unpacked `resources/`
    /// for a generated FMU, which reads its robot (robot.json, robot.urdf) from there at
    /// fmi2Instantiate (src/models/robot_resources.rs) and refuses to instantiate without.
    pub resource_location: Option<CString>,
    _lib: Library,
    _dir: tempfile::TempDir,
}

// SAFETY: the API is a set of plain C function pointers; the FMUs keep no global
// mutable state (checklist 8), so the library may be used from any thread.
unsafe impl Sync for Fmu {}
unsafe impl Send for Fmu {}

/// The repository's root (this crate is its `harness/` folder).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("harness/ is a folder of the repository")
        .to_path_buf()
}

/// The `name="value"` attribute in `xml` (first occurrence).
pub fn attribute<'a>(xml: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let start = xml.find(&key)? + key.len();
    let end = xml[start..].find('"')? + start;
    Some(&xml[start..end])
}

/// An FMU archive unpacked into a temporary directory (kept while this lives: the
/// `resources/` folder, and on Windows the loaded DLL) with its binary for the platform
/// the program runs on loaded and every FMI function resolved.
pub struct Loaded {
    /// The `modelIdentifier` of `<CoSimulation>`.
    pub identifier: String,
    /// The `guid` attribute of `modelDescription.xml`.
    pub guid: CString,
    pub model_description: String,
    /// `file://` URI of the unpacked `resources/` folder (for fmuResourceLocation).
    pub resources: CString,
    /// Whether the archive has a `resources/` folder.
    pub has_resources: bool,
    /// Name and value reference of every `<ScalarVariable>`, in document order.
    pub scalars: Vec<(String, u32)>,
    pub api: Api,
    pub lib: Library,
    pub dir: tempfile::TempDir,
}

/// An FMU archive unpacked into a temporary directory (kept while this lives), its
/// binary not loaded: what a test that links the model itself needs (the resources/
/// folder, the GUID, the variables).
pub struct Unpacked {
    /// The `modelIdentifier` of `<CoSimulation>`.
    pub identifier: String,
    /// The `guid` attribute of `modelDescription.xml`.
    pub guid: CString,
    pub model_description: String,
    /// Every scalar of `modelDescription.xml`, in document order.
    pub variables: Vec<Scalar>,
    pub dir: tempfile::TempDir,
}

impl Unpacked {
    /// The unpacked `resources/` folder.
    pub fn resources(&self) -> PathBuf {
        self.dir.path().join("resources")
    }
}

/// `target/fmu/<identifier>.fmu`, where scripts/build-fmus writes the FMUs.
pub fn fmu_path(identifier: &str) -> PathBuf {
    repo_root()
        .join("target/fmu")
        .join(format!("{identifier}.fmu"))
}

/// An archive unzipped into a temporary directory: the directory, its
/// `modelDescription.xml` and the `modelIdentifier` of `<CoSimulation>` (the same
/// attribute in FMI 2.0 and 3.0). Panics with a message naming the archive if it cannot.
pub(crate) fn unzip(path: &Path) -> (tempfile::TempDir, String, String) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; build the FMUs with scripts/build-fmus (or scripts/build-fmus --dev)",
            path.display()
        )
    });
    let dir = tempfile::Builder::new()
        .prefix("fmu-")
        .tempdir()
        .expect("a temporary directory");
    zip::ZipArchive::new(file)
        .expect("the .fmu is a zip archive")
        .extract(dir.path())
        .expect("the archive unpacks");
    let mut model_description = String::new();
    std::fs::File::open(dir.path().join("modelDescription.xml"))
        .expect("modelDescription.xml at the root of the archive")
        .read_to_string(&mut model_description)
        .expect("readable modelDescription.xml");
    let cs = &model_description[model_description
        .find("<CoSimulation")
        .expect("<CoSimulation>")..];
    let identifier = attribute(cs, "modelIdentifier")
        .expect("modelIdentifier")
        .to_string();
    (dir, model_description, identifier)
}

/// The attribute `name` of the root element `<fmiModelDescription>`.
pub(crate) fn root_attribute<'a>(model_description: &'a str, name: &str) -> &'a str {
    let root = &model_description[model_description
        .find("<fmiModelDescription")
        .expect("<fmiModelDescription>")..];
    attribute(root, name).unwrap_or_else(|| panic!("no {name} attribute"))
}

/// Opens the unpacked binary of the platform the program runs on (scripts/test-win64
/// runs the tests under wine against the win64 DLLs): `binaries/<folder>/<id>.so|dll`,
/// where the folder is the FMI 2 one (`linux64`, `win64`) or, with `fmi3`, the FMI 3
/// platform tuple of it (`x86_64-linux`, `x86_64-windows`).
pub(crate) fn open_binary(dir: &Path, identifier: &str, fmi3: bool) -> Library {
    let (platform, suffix) = if cfg!(windows) {
        ("win64", "dll")
    } else {
        ("linux64", "so")
    };
    let folder = if fmi3 {
        adaptive_jacobian_fmu::fmi3::platform_tuple(platform).expect("an FMI 3 platform")
    } else {
        platform
    };
    let binary = dir
        .join("binaries")
        .join(folder)
        .join(format!("{identifier}.{suffix}"));
    // SAFETY: loading the FMU's library runs no initialisers beyond Rust's std.
    unsafe { Library::new(&binary) }
        .unwrap_or_else(|e| panic!("dlopen of {}: {e}", binary.display()))
}

/// Unpacks the FMU at `path` (panics with a message naming it if it cannot).
pub fn unpack_archive(path: &Path) -> Unpacked {
    let (dir, model_description, identifier) = unzip(path);
    let guid = root_attribute(&model_description, "guid").to_string();
    let variables = parse_scalars(&model_description);
    Unpacked {
        identifier,
        guid: CString::new(guid).unwrap(),
        model_description,
        variables,
        dir,
    }
}

/// Unpacks and loads the FMU at `path` (panics with a message naming it if it cannot).
pub fn load_archive(path: &Path) -> Loaded {
    let unpacked = unpack_archive(path);
    let dir = unpacked.dir;
    let identifier = unpacked.identifier;
    let scalars = unpacked
        .variables
        .iter()
        .map(|v| (v.name.clone(), v.vr))
        .collect();
    let lib = open_binary(dir.path(), &identifier, false);
    // SAFETY: it is an FMI 2.0 FMU.
    let api = unsafe { Api::load(&lib) };
    let has_resources = dir.path().join("resources").is_dir();
    let resources = adaptive_jacobian_fmu::fmi2::resources::file_uri(&dir.path().join("resources"));
    Loaded {
        identifier,
        guid: unpacked.guid,
        model_description: unpacked.model_description,
        resources: CString::new(resources).unwrap(),
        has_resources,
        scalars,
        api,
        lib,
        dir,
    }
}

/// The name and kind of every FMU `scripts/build-fmus` builds, and the robot of
/// robots/robots.txt each generated one comes from: the three paper FMUs, then
/// `<name>Controller` and `<name>Plant` for each robot, in the file's order.
pub fn catalogue() -> Vec<(String, Kind, Option<String>)> {
    let mut out = vec![
        (
            Controller::MODEL_IDENTIFIER.to_string(),
            Kind::Controller,
            None,
        ),
        (Plant::MODEL_IDENTIFIER.to_string(), Kind::Plant, None),
        ("NullController".to_string(), Kind::Null, None),
    ];
    for robot in robot_names() {
        out.push((
            format!("{robot}Controller"),
            Kind::Controller,
            Some(robot.clone()),
        ));
        out.push((format!("{robot}Plant"), Kind::Plant, Some(robot)));
    }
    out
}

/// The robots of robots/robots.txt (its first column; the format is in its header).
pub fn robot_names() -> Vec<String> {
    let path = repo_root().join("robots/robots.txt");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| l.split_whitespace().next().unwrap().to_string())
        .collect()
}

fn load(identifier: &str, kind: Kind, robot: Option<String>) -> Fmu {
    let path = fmu_path(identifier);
    let loaded = load_archive(&path);
    assert_eq!(loaded.identifier, identifier, "{}", path.display());
    // The harness relies on this: the paper's FMUs have no resources, generated ones do.
    assert_eq!(
        loaded.has_resources,
        robot.is_some(),
        "{identifier}: resources/ folder"
    );
    let variables = parse_scalars(&loaded.model_description);
    Fmu {
        kind,
        robot,
        identifier: loaded.identifier,
        guid: loaded.guid,
        resource_location: loaded.has_resources.then_some(loaded.resources),
        variables,
        model_description: loaded.model_description,
        api: loaded.api,
        _lib: loaded.lib,
        _dir: loaded.dir,
    }
}

/// Every FMU of [`catalogue`], built if stale ([`fresh::ensure_fmus_built`]) and loaded
/// once per process (a missing one fails the load, naming it).
pub fn fmus() -> &'static [Fmu] {
    static FMUS: OnceLock<Vec<Fmu>> = OnceLock::new();
    FMUS.get_or_init(|| {
        fresh::ensure_fmus_built();
        catalogue()
            .into_iter()
            .map(|(id, kind, robot)| load(&id, kind, robot))
            .collect()
    })
}

/// The FMU whose modelIdentifier is `identifier`.
pub fn fmu_named(identifier: &str) -> &'static Fmu {
    fmus()
        .iter()
        .find(|f| f.identifier == identifier)
        .unwrap_or_else(|| panic!("{identifier} is not an FMU scripts/build-fmus builds"))
}

/// The paper's controller FMU.
pub fn controller_fmu() -> &'static Fmu {
    fmu_named(Controller::MODEL_IDENTIFIER)
}

/// The paper's plant FMU.
pub fn plant_fmu() -> &'static Fmu {
    fmu_named(Plant::MODEL_IDENTIFIER)
}

/// The controller and plant pairs that close a loop: the paper's, then each robot's.
pub fn pairs() -> Vec<(&'static Fmu, &'static Fmu)> {
    let mut out = vec![(controller_fmu(), plant_fmu())];
    for robot in robot_names() {
        out.push((
            fmu_named(&format!("{robot}Controller")),
            fmu_named(&format!("{robot}Plant")),
        ));
    }
    out
}

impl Fmu {
    /// The value reference of the scalar `name` (e.g. "theta[1]", "alpha").
    pub fn vr(&self, name: &str) -> u32 {
        self.scalar(name).vr
    }

    pub fn scalar(&self, name: &str) -> &Scalar {
        self.variables
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{} has no variable {name}", self.identifier))
    }

    /// The Real scalar of value reference `vr`.
    pub fn real_scalar(&self, vr: u32) -> &Scalar {
        self.variables
            .iter()
            .find(|v| v.vr == vr && v.base == BaseType::Real)
            .unwrap_or_else(|| panic!("{} has no Real of vr {vr}", self.identifier))
    }

    /// Value references of `name[1]`, `name[2]`, ... (or of `name` if it is a scalar).
    pub fn vrs(&self, name: &str) -> Vec<u32> {
        let prefix = format!("{name}[");
        let v: Vec<u32> = self
            .variables
            .iter()
            .filter(|v| v.name == name || v.name.starts_with(&prefix))
            .map(|v| v.vr)
            .collect();
        assert!(!v.is_empty(), "{} has no variable {name}", self.identifier);
        v
    }

    /// Scalars of `causality`: (base type, vr, start value as f64, 0 if none).
    pub fn scalars(&self, causality: Causality) -> Vec<(BaseType, u32, f64)> {
        self.variables
            .iter()
            .filter(|v| v.causality == causality)
            .map(|v| (v.base, v.vr, v.start.unwrap_or(0.0)))
            .collect()
    }

    /// Real value references of `causality`, in document order.
    pub fn reals(&self, causality: Causality) -> Vec<u32> {
        self.variables
            .iter()
            .filter(|v| v.causality == causality && v.base == BaseType::Real)
            .map(|v| v.vr)
            .collect()
    }

    /// A Real input and its start value (what a refused fmi2SetReal probes with, and what
    /// a NaN is written to for a discarded step): theta[1] of a controller, u[1] of a plant.
    pub fn probe_input(&self) -> (u32, f64) {
        let s = self.scalar(&format!("{}[1]", self.kind.probe_input_name()));
        (s.vr, s.start.unwrap_or(0.0))
    }

    /// A Real output: u[1] of a controller, theta[1] of a plant.
    pub fn probe_output(&self) -> u32 {
        self.vr(&format!("{}[1]", self.kind.probe_output_name()))
    }

    /// A fixed Real parameter, its start value, and a value that breaks a design rule
    /// (fmi2ExitInitializationMode then returns fmi2Error), [`Kind::invalid_parameter_rule`].
    pub fn invalid_parameter(&self) -> Option<(u32, f64, f64)> {
        let (name, bad) = self.kind.invalid_parameter_rule()?;
        let s = self.scalar(name);
        Some((s.vr, s.start.expect("a parameter has a start"), bad))
    }

    /// Whether a non-finite input makes fmi2DoStep return fmi2Discard (stepFailed).
    pub fn discards_non_finite_inputs(&self) -> bool {
        self.kind.discards_non_finite_inputs()
    }

    /// Another FMU of the project ([`Kind::other_identifier`]).
    pub fn other(&self) -> &'static Fmu {
        fmu_named(&self.kind.other_identifier(self.robot.as_deref()))
    }

    /// The fmuResourceLocation argument for fmi2Instantiate (see `resource_location`).
    pub fn resource_location_ptr(&self) -> *const c_char {
        self.resource_location
            .as_ref()
            .map_or(std::ptr::null(), |c| c.as_ptr())
    }
}

/// One message received by the logger callback.
#[derive(Clone, Debug)]
pub struct Message {
    pub instance: String,
    pub status: u32,
    pub category: String,
    /// The format argument as received; the FMUs always send "%s" plus one string.
    pub fmt: String,
    pub text: String,
}

/// Where the logger callback records the messages of one instance; its address is the
/// instance's `componentEnvironment`.
#[derive(Default)]
pub struct LogSink {
    messages: Mutex<Vec<Message>>,
}

impl LogSink {
    pub fn messages(&self) -> Vec<Message> {
        self.messages
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }
    pub fn clear(&self) {
        self.messages
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clear();
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    pub fn len(&self) -> usize {
        self.messages
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .len()
    }
}

pub(crate) unsafe fn text(s: *const c_char) -> String {
    if s.is_null() {
        "<NULL>".into()
    } else {
        // SAFETY: the FMU passes NUL-terminated strings.
        unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned()
    }
}

/// The logger callback, written as a NON-variadic function with exactly the arguments
/// the FMUs pass: format "%s" and ONE string. Stable Rust cannot define a C-variadic
/// function, so [`logger`] transmutes this one to the variadic `fmi2CallbackLogger`
/// type. On x86-64 System V (and AArch64 Linux) a variadic call passes its first six
/// integer/pointer arguments in the same registers as a non-variadic call (the
/// variadic caller only adds %al = number of vector registers used, which a
/// non-variadic callee ignores), so for this call the two are ABI-compatible. If the
/// format is not "%s" the sixth argument is not read (there may be none): the message
/// is recorded with the format as its text, and the tests that check the format fail.
unsafe extern "C" fn record(
    environment: fmi2ComponentEnvironment,
    instance_name: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    fmt: fmi2String,
    message: fmi2String,
) {
    if environment.is_null() {
        return;
    }
    // SAFETY: the environment is the LogSink the instance was created with, alive for
    // the instance's lifetime; the strings are NUL-terminated (FMI 2.0.5 §2.1.5).
    unsafe {
        let sink = &*(environment as *const LogSink);
        let fmt = text(fmt);
        let text = if fmt == "%s" {
            text(message)
        } else {
            fmt.clone()
        };
        let m = Message {
            instance: self::text(instance_name),
            status,
            category: self::text(category),
            fmt,
            text,
        };
        sink.messages
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(m);
    }
}

/// [`record`] as the variadic `fmi2CallbackLogger` (see there for why this is sound).
pub fn logger() -> sys::fmi2CallbackLogger {
    #[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
    compile_error!("the non-variadic logger is only known to be ABI-compatible on x86-64/AArch64");
    type Plain = unsafe extern "C" fn(
        fmi2ComponentEnvironment,
        fmi2String,
        fmi2Status,
        fmi2String,
        fmi2String,
        fmi2String,
    );
    type Variadic = <sys::fmi2CallbackLogger as NonNull>::Fn;
    let plain: Plain = record;
    // SAFETY: ABI-compatible for "%s" + one string on this target, see `record`.
    Some(unsafe { std::mem::transmute::<Plain, Variadic>(plain) })
}

/// Callbacks with the recording logger, no memory functions (as fmusim passes them).
pub fn callbacks(sink: &LogSink) -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: logger(),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: sink as *const LogSink as *mut c_void,
    }
}

/// One FMU instance, freed on drop.
pub struct Instance {
    pub fmu: &'static Fmu,
    pub c: fmi2Component,
    pub log: Box<LogSink>,
    /// The instance name given to fmi2Instantiate.
    pub name: String,
}

// SAFETY: an FMI instance may be used from any thread, one thread at a time; the
// LogSink is behind a Mutex.
unsafe impl Send for Instance {}

impl Instance {
    /// Instantiates `fmu` for Co-Simulation; panics if that fails.
    pub fn new(fmu: &'static Fmu, name: &str, logging_on: bool) -> Instance {
        let log = Box::<LogSink>::default();
        let cb = callbacks(&log);
        let cname = CString::new(name).unwrap();
        // SAFETY: valid arguments; the callbacks struct is copied by the FMU.
        let c = unsafe {
            (fmu.api.fmi2Instantiate)(
                cname.as_ptr(),
                CO_SIMULATION,
                fmu.guid.as_ptr(),
                fmu.resource_location_ptr(),
                &cb,
                0,
                logging_on as i32,
            )
        };
        assert!(
            !c.is_null(),
            "fmi2Instantiate of {} returned NULL: {:?}",
            fmu.identifier,
            log.messages()
        );
        Instance {
            fmu,
            c,
            log,
            name: name.into(),
        }
    }

    pub fn api(&self) -> &'static Api {
        &self.fmu.api
    }

    /// Frees the instance now.
    pub fn free(mut self) {
        self.free_now();
    }

    fn free_now(&mut self) {
        if !self.c.is_null() {
            // SAFETY: our component, not freed yet.
            unsafe { (self.fmu.api.fmi2FreeInstance)(self.c) };
            self.c = std::ptr::null_mut();
        }
    }

    pub fn messages(&self) -> Vec<Message> {
        self.log.messages()
    }
    pub fn clear_log(&self) {
        self.log.clear()
    }
    /// The texts of the recorded messages.
    pub fn texts(&self) -> Vec<String> {
        self.messages().into_iter().map(|m| m.text).collect()
    }
    /// Panics unless every message arrived with format "%s", this instance's name and
    /// a declared category.
    pub fn assert_log_well_formed(&self) {
        let declared = declared_categories(self.fmu);
        for m in self.messages() {
            assert_eq!(m.fmt, "%s", "message sent with format {:?}: {m:?}", m.fmt);
            assert_eq!(m.instance, self.name, "{m:?}");
            assert!(
                declared.contains(&m.category),
                "category {:?} is not declared in <LogCategories>: {m:?}",
                m.category
            );
        }
    }

    pub fn setup(&self, start: f64, stop: Option<f64>) -> u32 {
        // SAFETY: our component.
        unsafe {
            (self.api().fmi2SetupExperiment)(
                self.c,
                0,
                0.0,
                start,
                stop.is_some() as i32,
                stop.unwrap_or(0.0),
            )
        }
    }
    pub fn enter(&self) -> u32 {
        // SAFETY: our component.
        unsafe { (self.api().fmi2EnterInitializationMode)(self.c) }
    }
    pub fn exit(&self) -> u32 {
        // SAFETY: our component.
        unsafe { (self.api().fmi2ExitInitializationMode)(self.c) }
    }
    pub fn terminate(&self) -> u32 {
        // SAFETY: our component.
        unsafe { (self.api().fmi2Terminate)(self.c) }
    }
    pub fn reset(&self) -> u32 {
        // SAFETY: our component.
        unsafe { (self.api().fmi2Reset)(self.c) }
    }
    pub fn step(&self, t: f64, h: f64) -> u32 {
        // SAFETY: our component.
        unsafe { (self.api().fmi2DoStep)(self.c, t, h, 1) }
    }
    /// setupExperiment(t0) + enter + exit, each asserted OK.
    pub fn initialize(&self, t0: f64) {
        assert_eq!(self.setup(t0, None), OK);
        assert_eq!(self.enter(), OK);
        let s = self.exit();
        assert_eq!(s, OK, "{:?}", self.texts());
    }

    pub fn get_reals_status(&self, vrs: &[u32]) -> (u32, Vec<f64>) {
        let mut v = vec![f64::NAN; vrs.len()];
        // SAFETY: arrays of nvr elements.
        let s =
            unsafe { (self.api().fmi2GetReal)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) };
        (s, v)
    }
    /// GetReal, asserted OK.
    pub fn get_reals(&self, vrs: &[u32]) -> Vec<f64> {
        let (s, v) = self.get_reals_status(vrs);
        assert_eq!(s, OK, "fmi2GetReal {vrs:?}: {:?}", self.texts());
        v
    }
    pub fn get_real(&self, vr: u32) -> f64 {
        self.get_reals(&[vr])[0]
    }
    /// `n` consecutive Reals from `vr`.
    pub fn get_range(&self, vr: u32, n: u32) -> Vec<f64> {
        self.get_reals(&(vr..vr + n).collect::<Vec<_>>())
    }
    pub fn set_reals(&self, vrs: &[u32], values: &[f64]) -> u32 {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: arrays of nvr elements.
        unsafe { (self.api().fmi2SetReal)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    pub fn set_real(&self, vr: u32, value: f64) -> u32 {
        self.set_reals(&[vr], &[value])
    }
    pub fn get_integers_status(&self, vrs: &[u32]) -> (u32, Vec<i32>) {
        let mut v = vec![i32::MIN; vrs.len()];
        // SAFETY: arrays of nvr elements.
        let s =
            unsafe { (self.api().fmi2GetInteger)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) };
        (s, v)
    }
    pub fn get_integers(&self, vrs: &[u32]) -> Vec<i32> {
        let (s, v) = self.get_integers_status(vrs);
        assert_eq!(s, OK, "fmi2GetInteger {vrs:?}: {:?}", self.texts());
        v
    }
    pub fn set_integers(&self, vrs: &[u32], values: &[i32]) -> u32 {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: arrays of nvr elements.
        unsafe { (self.api().fmi2SetInteger)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    pub fn get_real_status(&self, kind: u32) -> (u32, f64) {
        let mut v = f64::NAN;
        // SAFETY: our component, a writable value.
        let s = unsafe { (self.api().fmi2GetRealStatus)(self.c, kind, &mut v) };
        (s, v)
    }
    pub fn get_boolean_status(&self, kind: u32) -> (u32, i32) {
        let mut v = -1;
        // SAFETY: our component, a writable value.
        let s = unsafe { (self.api().fmi2GetBooleanStatus)(self.c, kind, &mut v) };
        (s, v)
    }
    pub fn set_debug_logging(&self, on: bool, categories: &[&str]) -> u32 {
        let owned: Vec<CString> = categories
            .iter()
            .map(|c| CString::new(*c).unwrap())
            .collect();
        let ptrs: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: nCategories strings.
        unsafe { (self.api().fmi2SetDebugLogging)(self.c, on as i32, ptrs.len(), ptrs.as_ptr()) }
    }

    /// fmi2GetFMUstate into a new state, asserted OK.
    pub fn get_state(&self) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: our component, a NULL state to allocate.
        let st = unsafe { (self.api().fmi2GetFMUstate)(self.c, &mut s) };
        assert_eq!(st, OK, "fmi2GetFMUstate: {:?}", self.texts());
        assert!(!s.is_null());
        s
    }
    pub fn set_state(&self, s: fmi2FMUstate) -> u32 {
        // SAFETY: any state pointer is checked against the instance's list.
        unsafe { (self.api().fmi2SetFMUstate)(self.c, s) }
    }
    pub fn free_state(&self, s: &mut fmi2FMUstate) -> u32 {
        // SAFETY: as above.
        unsafe { (self.api().fmi2FreeFMUstate)(self.c, s) }
    }
    /// SerializedFMUstateSize + SerializeFMUstate, asserted OK.
    pub fn serialize(&self, s: fmi2FMUstate) -> Vec<u8> {
        serialized(
            // SAFETY: our component; any state pointer is checked by the FMU.
            |size| unsafe { (self.api().fmi2SerializedFMUstateSize)(self.c, s, size) },
            // SAFETY: a buffer of the length passed.
            |bytes| unsafe {
                (self.api().fmi2SerializeFMUstate)(
                    self.c,
                    s,
                    bytes.as_mut_ptr() as *mut c_char,
                    bytes.len(),
                )
            },
            OK,
            || self.texts(),
        )
    }
    /// DeSerializeFMUstate into a new state.
    pub fn deserialize(&self, bytes: &[u8]) -> Result<fmi2FMUstate, u32> {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: `bytes.len()` readable bytes.
        let st = unsafe {
            (self.api().fmi2DeSerializeFMUstate)(
                self.c,
                bytes.as_ptr() as *const c_char,
                bytes.len(),
                &mut s,
            )
        };
        deserialized(st, s, OK)
    }
    /// Everything the instance holds (state machine state, every variable, the model's
    /// internal state, time, stop time, last successful time), as the serialized bytes
    /// of a fresh FMU state. Two equal snapshots mean nothing observable changed.
    pub fn snapshot(&self) -> Vec<u8> {
        let mut s = self.get_state();
        let bytes = self.serialize(s);
        assert_eq!(self.free_state(&mut s), OK);
        assert!(s.is_null(), "fmi2FreeFMUstate sets the state to NULL");
        bytes
    }

    /// Parameters of the model: (base type, vr, start value as f64), scalar by scalar.
    pub fn parameters(&self) -> Vec<(BaseType, u32, f64)> {
        self.fmu.scalars(Causality::Parameter)
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        self.free_now();
    }
}

/// Number of Real value references of an FMU (one past the largest).
pub fn real_count(fmu: &Fmu) -> u32 {
    count(fmu, BaseType::Real)
}
/// Number of Integer value references of an FMU.
pub fn integer_count(fmu: &Fmu) -> u32 {
    count(fmu, BaseType::Integer)
}
fn count(fmu: &Fmu, base: BaseType) -> u32 {
    fmu.variables
        .iter()
        .filter(|v| v.base == base)
        .map(|v| v.vr + 1)
        .max()
        .unwrap_or(0)
}

/// The `<LogCategories>` of the packaged model description.
pub fn declared_categories(fmu: &Fmu) -> Vec<String> {
    categories_of(&fmu.model_description)
}

/// The `<LogCategories>` of a model description (either version).
pub(crate) fn categories_of(md: &str) -> Vec<String> {
    let Some(start) = md.find("<LogCategories>") else {
        return Vec::new();
    };
    let end = md[start..].find("</LogCategories>").unwrap() + start;
    md[start..end]
        .split("<Category ")
        .skip(1)
        .filter_map(|c| attribute(&format!(" {c}"), "name").map(str::to_string))
        .collect()
}

/// The bytes of an FMU state (either version): `size` asks its serialized size, `write`
/// serializes it into a buffer of that size; both asserted `ok` (with `texts`, the log,
/// in the message).
pub(crate) fn serialized(
    size: impl FnOnce(&mut usize) -> u32,
    write: impl FnOnce(&mut [u8]) -> u32,
    ok: u32,
    texts: impl Fn() -> Vec<String>,
) -> Vec<u8> {
    let mut n = 0usize;
    assert_eq!(
        size(&mut n),
        ok,
        "the serialized FMU state size: {:?}",
        texts()
    );
    let mut bytes = vec![0u8; n];
    assert_eq!(
        write(&mut bytes),
        ok,
        "the FMU state serialization: {:?}",
        texts()
    );
    bytes
}

/// The result of a deserialization (either version) that returned `status` and wrote
/// `state`: the state if `ok`, else the status (and nothing written).
pub(crate) fn deserialized(status: u32, state: *mut c_void, ok: u32) -> Result<*mut c_void, u32> {
    if status == ok {
        assert!(!state.is_null());
        Ok(state)
    } else {
        assert!(state.is_null(), "a refused deserialization wrote a state");
        Err(status)
    }
}

/// A closed loop of a controller FMU and a plant FMU, coupled here in Rust the same way
/// as `python/ajfmu/cosim.py`: at each step the controller samples the plant outputs
/// its inputs are named after (theta, theta_dot, x, x_dot), steps, and its `u` is held
/// by the plant over the step. [`ClosedLoop::new`] is the paper's case 1 (the
/// controller's defaults) with `max_substep = h` on the plant.
pub struct ClosedLoop {
    pub ctrl: Instance,
    pub plant: Instance,
    pub h: f64,
    pub k: u64,
    /// Controller parameters set before initialization, beyond the defaults.
    pub ctrl_parameters: Vec<(u32, f64)>,
    pub plant_parameters: Vec<(u32, f64)>,
    /// (plant output vr, controller input vr) of the measurements.
    measured: Vec<(u32, u32)>,
    /// (controller output vr, plant input vr) of u.
    actuated: Vec<(u32, u32)>,
    ctrl_outputs: Vec<u32>,
    plant_outputs: Vec<u32>,
}

/// What one closed-loop step produces: every output of both FMUs, as bit patterns.
pub type Sample = Vec<u64>;

impl ClosedLoop {
    pub const H: f64 = 1e-4;

    /// Fresh instances of the paper's pair (instantiated, not initialized), with the
    /// controller's `alpha` set.
    pub fn new(name: &str, alpha: f64) -> ClosedLoop {
        let mut lp = ClosedLoop::of(controller_fmu(), plant_fmu(), name);
        lp.ctrl_parameters
            .push((controller::vars().alpha.vr, alpha));
        lp
    }

    /// Fresh instances of any controller and plant pair, at their defaults.
    pub fn of(ctrl: &'static Fmu, plant: &'static Fmu, name: &str) -> ClosedLoop {
        let c = Instance::new(ctrl, &format!("{name}.controller"), false);
        let p = Instance::new(plant, &format!("{name}.plant"), false);
        ClosedLoop::with(c, p)
    }

    /// The loop over existing instances (in state instantiated).
    pub fn with(ctrl: Instance, plant: Instance) -> ClosedLoop {
        let inputs = |f: &Fmu| -> Vec<(String, u32)> {
            f.variables
                .iter()
                .filter(|v| v.causality == Causality::Input && v.base == BaseType::Real)
                .map(|v| (v.name.clone(), v.vr))
                .collect()
        };
        let (c, p) = (ctrl.fmu, plant.fmu);
        let matched = |from: &Fmu, to: &Fmu, names: &[&str]| -> Vec<(u32, u32)> {
            let to_inputs = inputs(to);
            let pairs: Vec<(u32, u32)> = from
                .variables
                .iter()
                .filter(|v| v.causality == Causality::Output)
                .filter(|v| names.iter().any(|n| v.name.starts_with(&format!("{n}["))))
                .filter_map(|v| {
                    to_inputs
                        .iter()
                        .find(|(n, _)| *n == v.name)
                        .map(|&(_, vr)| (v.vr, vr))
                })
                .collect();
            assert!(
                !pairs.is_empty(),
                "{} -> {}: nothing to connect",
                from.identifier,
                to.identifier
            );
            pairs
        };
        let measured = matched(p, c, &["theta", "theta_dot", "x", "x_dot"]);
        let actuated = matched(c, p, &["u"]);
        // Every measured input of the controller and every current of the plant is wired.
        let wired = |f: &Fmu, names: &[&str]| {
            inputs(f)
                .iter()
                .filter(|(n, _)| names.iter().any(|p| n.starts_with(&format!("{p}["))))
                .count()
        };
        assert_eq!(
            measured.len(),
            wired(c, &["theta", "theta_dot", "x", "x_dot"])
        );
        assert_eq!(actuated.len(), wired(p, &["u"]));
        ClosedLoop {
            h: Self::H,
            k: 0,
            ctrl_parameters: Vec::new(),
            plant_parameters: vec![(p.vr("max_substep"), Self::H)],
            measured,
            actuated,
            ctrl_outputs: c.reals(Causality::Output),
            plant_outputs: p.reals(Causality::Output),
            ctrl,
            plant,
        }
    }

    /// setupExperiment, parameters, initialization of both (plant first, then the
    /// controller with the plant's initial outputs as its inputs).
    pub fn initialize(&mut self) {
        self.k = 0;
        for (inst, params) in [
            (&self.plant, &self.plant_parameters),
            (&self.ctrl, &self.ctrl_parameters),
        ] {
            assert_eq!(inst.setup(0.0, None), OK);
            for &(vr, v) in params.iter() {
                assert_eq!(inst.set_real(vr, v), OK, "{:?}", inst.texts());
            }
            assert_eq!(inst.enter(), OK);
        }
        assert_eq!(self.plant.exit(), OK, "{:?}", self.plant.texts());
        self.measure();
        assert_eq!(self.ctrl.exit(), OK, "{:?}", self.ctrl.texts());
    }

    /// The plant's measurements to the controller's inputs.
    fn measure(&self) {
        let (from, to): (Vec<u32>, Vec<u32>) = self.measured.iter().copied().unzip();
        let y = self.plant.get_reals(&from);
        assert_eq!(self.ctrl.set_reals(&to, &y), OK, "{:?}", self.ctrl.texts());
    }

    pub fn time(&self) -> f64 {
        self.k as f64 * self.h
    }

    /// One communication step of both; returns every output after it.
    pub fn step(&mut self) -> Sample {
        let t = self.time();
        self.measure();
        let s = self.ctrl.step(t, self.h);
        assert!(
            s == OK || s == WARNING,
            "{} step at {t}: {} {:?}",
            self.ctrl.fmu.identifier,
            status_name(s),
            self.ctrl.texts()
        );
        let (from, to): (Vec<u32>, Vec<u32>) = self.actuated.iter().copied().unzip();
        let u = self.ctrl.get_reals(&from);
        assert_eq!(self.plant.set_reals(&to, &u), OK);
        let s = self.plant.step(t, self.h);
        assert!(
            s == OK || s == WARNING,
            "{} step at {t}: {} {:?}",
            self.plant.fmu.identifier,
            status_name(s),
            self.plant.texts()
        );
        self.k += 1;
        self.outputs()
    }

    /// Every output of both FMUs now (bit patterns).
    pub fn outputs(&self) -> Sample {
        let c = self.ctrl.get_reals(&self.ctrl_outputs);
        let p = self.plant.get_reals(&self.plant_outputs);
        c.iter().chain(p.iter()).map(|v| v.to_bits()).collect()
    }

    /// `n` steps; the samples.
    pub fn run(&mut self, n: usize) -> Vec<Sample> {
        (0..n).map(|_| self.step()).collect()
    }
}

/// Seeded xorshift64* generator (no dependency; the seed is printed by its users).
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed.max(1))
    }
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    /// Uniform in 0..n (n > 0).
    pub fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n
    }
    pub fn chance(&mut self, percent: u64) -> bool {
        self.below(100) < percent
    }
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len() as u64) as usize]
    }
}

/// Calls every function of the API that takes a component with `c` and otherwise valid
/// arguments; returns each function's status, and the FMU state variable that the state
/// functions were given (NULL unless one of them wrote it).
///
/// # Safety
/// `c` is NULL or any pointer the FMU is expected to check before use.
pub unsafe fn call_every_function(
    api: &Api,
    c: fmi2Component,
) -> (Vec<(&'static str, u32)>, fmi2FMUstate) {
    let cat = CString::new("logEvents").unwrap();
    let cats = [cat.as_ptr()];
    let vr = [0u32];
    let mut real = [0.0];
    let mut int = [0];
    let mut string: [*const c_char; 1] = [std::ptr::null()];
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    let mut size = 0usize;
    let mut buffer = [0 as c_char; 16];
    let mut status = 0u32;
    let mut b = 0;
    // SAFETY: every argument but the component is valid.
    let results: Vec<(&'static str, u32)> = unsafe {
        vec![
            (
                "fmi2SetDebugLogging",
                (api.fmi2SetDebugLogging)(c, 1, 1, cats.as_ptr()),
            ),
            (
                "fmi2SetupExperiment",
                (api.fmi2SetupExperiment)(c, 0, 0.0, 0.0, 0, 0.0),
            ),
            (
                "fmi2EnterInitializationMode",
                (api.fmi2EnterInitializationMode)(c),
            ),
            (
                "fmi2ExitInitializationMode",
                (api.fmi2ExitInitializationMode)(c),
            ),
            ("fmi2Terminate", (api.fmi2Terminate)(c)),
            ("fmi2Reset", (api.fmi2Reset)(c)),
            (
                "fmi2GetReal",
                (api.fmi2GetReal)(c, vr.as_ptr(), 1, real.as_mut_ptr()),
            ),
            (
                "fmi2GetInteger",
                (api.fmi2GetInteger)(c, vr.as_ptr(), 1, int.as_mut_ptr()),
            ),
            (
                "fmi2GetBoolean",
                (api.fmi2GetBoolean)(c, vr.as_ptr(), 1, int.as_mut_ptr()),
            ),
            (
                "fmi2GetString",
                (api.fmi2GetString)(c, vr.as_ptr(), 1, string.as_mut_ptr()),
            ),
            (
                "fmi2SetReal",
                (api.fmi2SetReal)(c, vr.as_ptr(), 1, real.as_ptr()),
            ),
            (
                "fmi2SetInteger",
                (api.fmi2SetInteger)(c, vr.as_ptr(), 1, int.as_ptr()),
            ),
            (
                "fmi2SetBoolean",
                (api.fmi2SetBoolean)(c, vr.as_ptr(), 1, int.as_ptr()),
            ),
            (
                "fmi2SetString",
                (api.fmi2SetString)(c, vr.as_ptr(), 1, string.as_ptr()),
            ),
            ("fmi2GetFMUstate", (api.fmi2GetFMUstate)(c, &mut state)),
            ("fmi2SetFMUstate", (api.fmi2SetFMUstate)(c, state)),
            ("fmi2FreeFMUstate", (api.fmi2FreeFMUstate)(c, &mut state)),
            (
                "fmi2SerializedFMUstateSize",
                (api.fmi2SerializedFMUstateSize)(c, state, &mut size),
            ),
            (
                "fmi2SerializeFMUstate",
                (api.fmi2SerializeFMUstate)(c, state, buffer.as_mut_ptr(), buffer.len()),
            ),
            (
                "fmi2DeSerializeFMUstate",
                (api.fmi2DeSerializeFMUstate)(c, buffer.as_ptr(), buffer.len(), &mut state),
            ),
            (
                "fmi2GetDirectionalDerivative",
                (api.fmi2GetDirectionalDerivative)(
                    c,
                    vr.as_ptr(),
                    1,
                    vr.as_ptr(),
                    1,
                    real.as_ptr(),
                    real.as_mut_ptr(),
                ),
            ),
            (
                "fmi2SetRealInputDerivatives",
                (api.fmi2SetRealInputDerivatives)(c, vr.as_ptr(), 1, int.as_ptr(), real.as_ptr()),
            ),
            (
                "fmi2GetRealOutputDerivatives",
                (api.fmi2GetRealOutputDerivatives)(
                    c,
                    vr.as_ptr(),
                    1,
                    int.as_ptr(),
                    real.as_mut_ptr(),
                ),
            ),
            ("fmi2DoStep", (api.fmi2DoStep)(c, 0.0, 1e-3, 0)),
            ("fmi2CancelStep", (api.fmi2CancelStep)(c)),
            (
                "fmi2GetStatus",
                (api.fmi2GetStatus)(c, DO_STEP_STATUS, &mut status),
            ),
            (
                "fmi2GetRealStatus",
                (api.fmi2GetRealStatus)(c, LAST_SUCCESSFUL_TIME, real.as_mut_ptr()),
            ),
            (
                "fmi2GetIntegerStatus",
                (api.fmi2GetIntegerStatus)(c, DO_STEP_STATUS, int.as_mut_ptr()),
            ),
            (
                "fmi2GetBooleanStatus",
                (api.fmi2GetBooleanStatus)(c, TERMINATED, &mut b),
            ),
            (
                "fmi2GetStringStatus",
                (api.fmi2GetStringStatus)(c, PENDING_STATUS, string.as_mut_ptr()),
            ),
        ]
    };
    (results, state)
}
