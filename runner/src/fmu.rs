//! A packaged `.fmu` loaded through the `fmi` crate: unzipped once per process
//! (fmi::import::from_path), its variables read from its own modelDescription.xml, and
//! one Co-Simulation instance per run.
//!
//! The `fmi` crate's schema does not keep the `min`/`max` of a variable, so the runner
//! reads name, value reference, causality, type and declared range from the unzipped
//! modelDescription.xml itself: whatever the FMUs declare (now or after a change of
//! their variables) is what a spec is checked against.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::{Fmi2Error, Fmi2Res};
use fmi::traits::{FmiImport, FmiInstance};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Component {
    Controller,
    Plant,
}

/// A value to set on an FMU (what a spec key resolves to, runner/src/spec.rs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SetValue {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
}

#[derive(Clone, Debug)]
pub struct Variable {
    pub value_reference: u32,
    pub causality: String,
    pub var_type: VarType,
    pub min: Option<f64>,
    pub max: Option<f64>,
}

/// The variables of one FMU, by name.
#[derive(Debug)]
pub struct ModelVariables {
    pub model_name: String,
    by_name: HashMap<String, Variable>,
    /// The names in the order of the modelDescription.xml.
    names: Vec<String>,
}

impl ModelVariables {
    pub fn parse(xml: &str) -> Result<ModelVariables, String> {
        let doc = roxmltree::Document::parse(xml).map_err(|e| e.to_string())?;
        let root = doc.root_element();
        let model_name = root.attribute("modelName").unwrap_or("?").to_string();
        let mut by_name = HashMap::new();
        let mut names = Vec::new();
        for sv in root
            .descendants()
            .filter(|n| n.has_tag_name("ScalarVariable"))
        {
            let name = sv
                .attribute("name")
                .ok_or("a ScalarVariable without name")?;
            let value_reference = sv
                .attribute("valueReference")
                .and_then(|v| v.parse().ok())
                .ok_or_else(|| format!("{name}: no valueReference"))?;
            let Some(typed) = sv.children().find(|n| n.is_element()) else {
                return Err(format!("{name}: no type element"));
            };
            let var_type = match typed.tag_name().name() {
                "Real" => VarType::Real,
                "Integer" => VarType::Integer,
                "Boolean" => VarType::Boolean,
                "String" => VarType::String,
                "Enumeration" => VarType::Enumeration,
                other => return Err(format!("{name}: unknown type {other}")),
            };
            let bound = |attr: &str| -> Result<Option<f64>, String> {
                typed
                    .attribute(attr)
                    .map(|v| {
                        v.parse::<f64>()
                            .map_err(|_| format!("{name}: {attr} = {v:?} is not a number"))
                    })
                    .transpose()
            };
            names.push(name.to_string());
            by_name.insert(
                name.to_string(),
                Variable {
                    value_reference,
                    causality: sv.attribute("causality").unwrap_or("local").to_string(),
                    // An Enumeration is set with fmi2SetInteger.
                    var_type: if var_type == VarType::Enumeration {
                        VarType::Integer
                    } else {
                        var_type
                    },
                    min: bound("min")?,
                    max: bound("max")?,
                },
            );
        }
        Ok(ModelVariables {
            model_name,
            by_name,
            names,
        })
    }

    pub fn get(&self, name: &str) -> Option<&Variable> {
        self.by_name.get(name)
    }

    /// The variables in the order of the modelDescription.xml.
    pub fn in_order(&self) -> impl Iterator<Item = (&str, &Variable)> {
        self.names.iter().map(|n| (n.as_str(), &self.by_name[n]))
    }

    /// The length of the array `base[1]`, `base[2]`, ... (0 if there is no `base[1]`).
    pub fn array_len(&self, base: &str) -> usize {
        (1..)
            .take_while(|i| self.by_name.contains_key(&format!("{base}[{i}]")))
            .count()
    }

    /// The value references of the Real array `base[1..len]`.
    pub fn real_array(&self, base: &str, len: usize) -> Result<Vec<u32>, String> {
        (1..=len)
            .map(|i| self.real_vr(&format!("{base}[{i}]")))
            .collect()
    }

    /// The value reference of a Real variable the master couples.
    pub fn real_vr(&self, name: &str) -> Result<u32, String> {
        match self.get(name) {
            Some(v) if v.var_type == VarType::Real => Ok(v.value_reference),
            Some(_) => Err(format!("{}: {name} is not a Real", self.model_name)),
            None => Err(format!("{} has no variable {name}", self.model_name)),
        }
    }
}

/// An unzipped FMU (the temporary directory lives as long as this value).
pub struct LoadedFmu {
    pub path: PathBuf,
    pub variables: ModelVariables,
    import: Fmi2Import,
}

impl LoadedFmu {
    pub fn load(path: &Path) -> Result<LoadedFmu, String> {
        if !path.is_file() {
            return Err(format!(
                "{} does not exist (build the FMUs with scripts/build-fmus)",
                path.display()
            ));
        }
        let import = fmi::import::from_path::<Fmi2Import>(path)
            .map_err(|e| format!("{}: cannot import: {e}", path.display()))?;
        let xml_path = import.archive_path().join("modelDescription.xml");
        let xml = std::fs::read_to_string(&xml_path)
            .map_err(|e| format!("{}: {e}", xml_path.display()))?;
        let variables = ModelVariables::parse(&xml)
            .map_err(|e| format!("{}: modelDescription.xml: {e}", path.display()))?;
        Ok(LoadedFmu {
            path: path.to_path_buf(),
            variables,
            import,
        })
    }

    pub fn instantiate(&self, name: &str) -> Result<Slave, String> {
        let instance = self
            .import
            .instantiate_cs(name, false, false)
            .map_err(|e| format!("{}: fmi2Instantiate: {e}", self.path.display()))?;
        Ok(Slave {
            name: name.to_string(),
            instance,
        })
    }
}

/// What a refused call means for the run.
#[derive(Debug)]
pub enum Refused {
    /// fmi2DoStep(t, h) returned fmi2Discard, fmi2Error or fmi2Fatal: the run diverged
    /// at t.
    Step { t: f64, message: String },
    /// Any other call refused (setting a value, initialization): the run did not start.
    Call(String),
}

/// One Co-Simulation instance (freed on drop).
pub struct Slave {
    name: String,
    instance: InstanceCS,
}

fn call<T>(name: &str, what: &str, r: Result<T, Fmi2Error>) -> Result<T, Refused> {
    r.map_err(|e| Refused::Call(format!("{name}: {what}: {e}")))
}

impl Slave {
    pub fn set(&mut self, vr: u32, value: SetValue) -> Result<(), Refused> {
        let r = match value {
            SetValue::Real(x) => Common::set_real(&mut self.instance, &[vr], &[x]).map(|_| ()),
            SetValue::Integer(i) => {
                Common::set_integer(&mut self.instance, &[vr], &[i]).map(|_| ())
            }
            SetValue::Boolean(b) => {
                Common::set_boolean(&mut self.instance, &[vr], &[b as i32]).map(|_| ())
            }
        };
        call(&self.name, &format!("set vr {vr} = {value:?}"), r)
    }

    /// `fmi2SetupExperiment(start = 0)` and `fmi2EnterInitializationMode`.
    pub fn enter_initialization(&mut self) -> Result<(), Refused> {
        let r = FmiInstance::enter_initialization_mode(&mut self.instance, None, 0.0, None);
        call(&self.name, "enter initialization mode", r.map(|_| ()))
    }

    pub fn exit_initialization(&mut self) -> Result<(), Refused> {
        let r = FmiInstance::exit_initialization_mode(&mut self.instance);
        call(&self.name, "exit initialization mode", r.map(|_| ()))
    }

    #[inline]
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Refused> {
        match Common::set_real(&mut self.instance, vrs, values) {
            Ok(_) => Ok(()),
            Err(e) => Err(Refused::Call(format!("{}: fmi2SetReal: {e}", self.name))),
        }
    }

    #[inline]
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), Refused> {
        match Common::get_real(&mut self.instance, vrs, values) {
            Ok(_) => Ok(()),
            Err(e) => Err(Refused::Call(format!("{}: fmi2GetReal: {e}", self.name))),
        }
    }

    /// fmi2DoStep(t, h); Ok(true) if it returned fmi2Warning.
    #[inline]
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<bool, Refused> {
        match CoSimulation::do_step(&self.instance, t, h, true) {
            Ok(r) => Ok(matches!(r, Fmi2Res::Warning)),
            Err(e) => Err(Refused::Step {
                t,
                message: format!("{}: fmi2DoStep({t}, {h}): {e}", self.name),
            }),
        }
    }

    pub fn terminate(&mut self) {
        let _ = FmiInstance::terminate(&mut self.instance);
    }
}
