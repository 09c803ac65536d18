//! The sweep spec (issue 10), shared by `ajfmu-run` and `scripts/sweep`:
//!
//! ```json
//! {"controller": "target/fmu/AdaptiveJacobianController.fmu",
//!  "plant": "target/fmu/PlanarArmPlant.fmu",
//!  "h": 1e-4, "T": 20.0, "coupling": "gauss-seidel",
//!  "base": {"controller.alpha": 3.2, "plant.max_substep": 1e-4},
//!  "grid": {"plant.theta0[1]": [0.5, 1.0, 1.5], "plant.theta0[2]": [0.3, 0.6]},
//!  "cases": [{"controller.law": 3}]}
//! ```
//!
//! The runs are the Cartesian product of `grid` (the first key varies slowest), times
//! each of `cases` (innermost); run `i` is the i-th of that order, whatever subset of runs
//! a process executes, so that a run is identified by its id and its key values alike.
//! `base` applies to every run, then the grid values, then the case values. Every key is
//! `<component>.<variable name>` and is checked against the component's
//! modelDescription.xml (name, causality, type, declared min/max) before any run.
//!
//! The spec names the two FMUs, so the same format serves the paper's pair and every
//! generated one (`target/fmu/<Name>Controller.fmu`, `<Name>Plant.fmu`): the runner
//! couples them by name (runner/src/sim.rs, `Ports`).
//!
//! Some keys are the master's, not a component's; each may be given at the top level
//! (for every run) and as a key of `grid` or `cases` (overriding it for those runs), never
//! in `base`:
//! - `h` (the communication step), `T` (the end time) and `record_dt` (the sampling
//!   interval of the metrics, 1 ms by default); every run's h must divide its T and its
//!   record_dt;
//! - `noise.<output>` (top level: `"noise": {"<output>": sd}`): the controller gets each
//!   element of the plant output `<output>` (e.g. `x`, the measured task position) plus
//!   seeded Gaussian noise of standard deviation sd (default: none);
//! - `noise_seed`: the seed of that noise, an integer >= 0 (default 1); a run's noise
//!   depends on its seed only, not on its id or batch;
//! - `delay_steps`: every measurement reaches the controller that many communication
//!   steps late (default 0; the first measurement is repeated at the start);
//! - `kt_from_plant`: true: before each controller step the master sets the controller's
//!   `step_check_KT` to the plant's scheduled KT(t) (its parameters KT0, KT1, KT2, t_KT1,
//!   t_KT2), the master that knows KT of the online step-size check (docs/design.md).
//!
//! `windows`, a list of [a, b] (seconds), adds the RMSE of e over the samples in [a, b]
//! to the output; `track`, a list of `"<component>.<variable>"` (Real), adds the min and
//! max of each over the run (and over each window), read after every step of its
//! component, the time of the min, and, for a key given as `{"key": "<component>.
//! <variable>", "below_h": true}`, the first t_k at which the value fell below the run's
//! communication step (for a step-size bound such as the controller's `step_bound`;
//! runner/src/sim.rs).

use std::collections::HashSet;
use std::path::PathBuf;

use serde_json::{Number, Value};

use crate::json::Json;

pub use crate::fmu::SetValue;
use crate::fmu::{Component, ModelVariables, VarType};

/// How the master couples the two FMUs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Coupling {
    /// At each t_k the controller gets the plant's outputs at t_k and steps, then the
    /// plant gets the new u and steps (the project's scheme, python/ajfmu/cosim.py).
    GaussSeidel,
    /// Both step from the values exchanged after the previous step: the plant integrates
    /// [t_k, t_k + h] with the u computed at t_(k-1) (what libcosim's fixed-step
    /// algorithm does).
    Jacobi,
}

/// A value to set: a key resolved against a modelDescription.xml.
#[derive(Clone, Debug)]
pub struct Setting {
    pub component: Component,
    pub value_reference: u32,
    pub value: SetValue,
}

/// One run: its id, the values of the grid and case keys (in column order) as they are
/// written, and every setting (base, grid, case) in the order they are applied.
#[derive(Clone, Debug)]
pub struct Run {
    pub id: usize,
    pub key_values: Vec<String>,
    pub settings: Vec<Setting>,
    /// Communication step of this run (the spec's `h`, or the run's `h` key).
    pub h: f64,
    /// Number of communication steps, T / h.
    pub steps: usize,
    /// Samples every `record_every` steps (record_dt / h).
    pub record_every: usize,
    /// The master's measurement model and KT schedule for this run.
    pub master: MasterOptions,
}

/// The master's options of a run (the module doc).
#[derive(Clone, Debug, PartialEq)]
pub struct MasterOptions {
    /// (plant output base name, standard deviation) of the measurement noise.
    pub noise: Vec<(String, f64)>,
    pub noise_seed: u64,
    pub delay_steps: usize,
    pub kt_from_plant: bool,
}

impl Default for MasterOptions {
    fn default() -> Self {
        MasterOptions {
            noise: Vec::new(),
            noise_seed: 1,
            delay_steps: 0,
            kt_from_plant: false,
        }
    }
}

impl MasterOptions {
    /// Whether the controller gets other measurements than the plant's outputs.
    pub fn alters_measurements(&self) -> bool {
        self.delay_steps > 0 || self.noise.iter().any(|(_, sd)| *sd > 0.0)
    }

    fn apply(&mut self, option: &MasterOption) {
        match option {
            MasterOption::Noise(name, sd) => match self.noise.iter_mut().find(|(n, _)| n == name) {
                Some(entry) => entry.1 = *sd,
                None => self.noise.push((name.clone(), *sd)),
            },
            MasterOption::Seed(s) => self.noise_seed = *s,
            MasterOption::Delay(d) => self.delay_steps = *d,
            MasterOption::KtFromPlant(b) => self.kt_from_plant = *b,
        }
    }
}

/// A Real variable whose min and max over the run the output reports (`track`).
#[derive(Clone, Debug)]
pub struct Tracked {
    pub key: String,
    pub component: Component,
    pub value_reference: u32,
    /// Report the first t_k at which the value < h.
    pub below_h: bool,
}

/// A resolved grid or case value: a setting of a component, or the master's h or T.
#[derive(Clone, Debug)]
enum Resolved {
    Fmu(Setting),
    Step(f64),
    End(f64),
    Record(f64),
    Master(MasterOption),
}

#[derive(Clone, Debug, PartialEq)]
enum MasterOption {
    Noise(String, f64),
    Seed(u64),
    Delay(usize),
    KtFromPlant(bool),
}

/// The keys of the master (not of a component) that a grid or case may hold (and
/// `noise.<output>`).
const MASTER_KEYS: [&str; 6] = [
    "h",
    "T",
    "record_dt",
    "noise_seed",
    "delay_steps",
    "kt_from_plant",
];

/// The master keys that are positive numbers (the others: [`master_option`]).
const STEP_KEYS: [&str; 3] = ["h", "T", "record_dt"];

fn is_master_key(key: &str) -> bool {
    MASTER_KEYS.contains(&key) || key.starts_with("noise.")
}

/// A master option's value, checked.
fn master_option(key: &str, value: &Value) -> Result<MasterOption, String> {
    let count = || {
        value
            .as_u64()
            .ok_or_else(|| format!("\"{key}\" = {value} must be an integer >= 0"))
    };
    match key {
        "noise_seed" => Ok(MasterOption::Seed(count()?)),
        "delay_steps" => {
            let d = count()?;
            usize::try_from(d)
                .ok()
                .filter(|d| *d <= 1_000_000)
                .map(MasterOption::Delay)
                .ok_or_else(|| format!("\"{key}\" = {value} is too large"))
        }
        "kt_from_plant" => value
            .as_bool()
            .map(MasterOption::KtFromPlant)
            .ok_or_else(|| format!("\"{key}\" = {value} must be true or false")),
        _ => {
            let name = key.strip_prefix("noise.").unwrap_or_default();
            if name.is_empty() || name.contains(['.', '[', ']']) {
                return Err(format!(
                    "\"{key}\": noise keys are \"noise.<plant output>\", e.g. \"noise.x\""
                ));
            }
            value
                .as_f64()
                .filter(|x| x.is_finite() && *x >= 0.0)
                .map(|sd| MasterOption::Noise(name.to_string(), sd))
                .ok_or_else(|| format!("\"{key}\" = {value} must be a standard deviation >= 0"))
        }
    }
}

#[derive(Debug)]
pub struct Spec {
    pub controller: PathBuf,
    pub plant: PathBuf,
    /// The communication step of the runs without an `h` key (each run's: [`Run::h`]).
    pub h: f64,
    pub coupling: Coupling,
    pub t_end: f64,
    pub record_dt: f64,
    /// RMSE windows [a, b] (s), in the order of their output columns.
    pub windows: Vec<(f64, f64)>,
    /// The grid keys then the case keys: the key columns of the output.
    pub key_names: Vec<String>,
    /// The master options given at the top level (each run's: [`Run::master`]).
    pub master: MasterOptions,
    /// The `track` keys, in their order, and whether each reports `below_h`.
    pub track: Vec<(String, bool)>,
    base: Vec<(String, Value)>,
    grid: Vec<(String, Vec<Value>)>,
    cases: Vec<Vec<(String, Value)>>,
}

const TOP_LEVEL: [&str; 15] = [
    "controller",
    "plant",
    "h",
    "T",
    "coupling",
    "record_dt",
    "base",
    "grid",
    "cases",
    "windows",
    "noise",
    "noise_seed",
    "delay_steps",
    "kt_from_plant",
    "track",
];

fn number(obj: &Json, key: &str, default: Option<f64>) -> Result<f64, String> {
    match obj.get(key) {
        None => default.ok_or_else(|| format!("the spec has no \"{key}\"")),
        Some(v) => v
            .to_value()
            .as_f64()
            .filter(|x| x.is_finite() && *x > 0.0)
            .ok_or_else(|| format!("\"{key}\" = {v} must be a positive number")),
    }
}

/// The members of an object, in their order.
fn members(v: Option<&Json>, what: &str) -> Result<Vec<(String, Value)>, String> {
    match v {
        None => Ok(Vec::new()),
        Some(Json::Object(m)) => Ok(m.iter().map(|(k, v)| (k.clone(), v.to_value())).collect()),
        Some(_) => Err(format!(
            "{what} must be an object of \"<component>.<variable>\": value"
        )),
    }
}

/// Integer n with n * step = span to 1e-9 relative, as python/ajfmu/cosim.py requires.
fn whole_multiple(span: f64, step: f64, what: &str) -> Result<usize, String> {
    let n = (span / step).round();
    if n < 1.0 || ((n * step - span).abs() > 1e-9 * span.abs()) {
        return Err(format!("{what}: {step} does not divide {span}"));
    }
    Ok(n as usize)
}

impl Spec {
    /// Parses the spec text (structure only: the keys are checked by [`Spec::runs`]).
    pub fn parse(text: &str) -> Result<Spec, String> {
        let root = Json::parse(text).map_err(|e| format!("the spec is not JSON: {e}"))?;
        let Json::Object(entries) = &root else {
            return Err("the spec must be a JSON object".into());
        };
        for (key, _) in entries {
            if !TOP_LEVEL.contains(&key.as_str()) {
                return Err(format!(
                    "unknown spec entry \"{key}\" (known: {})",
                    TOP_LEVEL.join(", ")
                ));
            }
        }
        let obj = &root;
        let path = |key: &str| -> Result<PathBuf, String> {
            obj.get(key)
                .and_then(|v| v.to_value().as_str().map(PathBuf::from))
                .ok_or_else(|| format!("\"{key}\" must be the path of the {key} FMU"))
        };
        let h = number(obj, "h", None)?;
        let t_end = number(obj, "T", None)?;
        let record_dt = number(obj, "record_dt", Some(1e-3))?;
        // the top-level h and T must fit even if every run overrides them
        whole_multiple(t_end, h, "h")?;
        whole_multiple(record_dt, h, "h does not divide record_dt")?;
        let coupling = match obj.get("coupling").map(Json::to_value) {
            None => Coupling::GaussSeidel,
            Some(Value::String(c)) if c == "gauss-seidel" => Coupling::GaussSeidel,
            Some(Value::String(c)) if c == "jacobi" => Coupling::Jacobi,
            Some(c) => {
                return Err(format!(
                    "\"coupling\" = {c} must be \"gauss-seidel\" or \"jacobi\""
                ))
            }
        };
        let mut windows = Vec::new();
        match obj.get("windows").map(Json::to_value) {
            None => {}
            Some(Value::Array(list)) => {
                for w in &list {
                    let pair = w.as_array().and_then(|a| match a.as_slice() {
                        [a, b] => Some((a.as_f64()?, b.as_f64()?)),
                        _ => None,
                    });
                    match pair {
                        Some((a, b)) if a.is_finite() && b.is_finite() && 0.0 <= a && a <= b => {
                            windows.push((a, b))
                        }
                        _ => {
                            return Err(format!(
                                "\"windows\": {w} must be [a, b] with 0 <= a <= b (s)"
                            ))
                        }
                    }
                }
            }
            Some(w) => return Err(format!("\"windows\" = {w} must be a list of [a, b]")),
        }
        let mut master = MasterOptions::default();
        for key in ["noise_seed", "delay_steps", "kt_from_plant"] {
            if let Some(v) = obj.get(key) {
                master.apply(&master_option(key, &v.to_value())?);
            }
        }
        for (name, sd) in members(obj.get("noise"), "\"noise\"")? {
            master.apply(&master_option(&format!("noise.{name}"), &sd)?);
        }
        let mut track = Vec::new();
        match obj.get("track").map(Json::to_value) {
            None => {}
            Some(Value::Array(list)) => {
                for k in list {
                    let entry = match &k {
                        Value::String(key) => Some((key.clone(), false)),
                        Value::Object(o)
                            if o.keys().all(|x| x == "key" || x == "below_h")
                                && o.get("below_h").is_none_or(Value::is_boolean) =>
                        {
                            o.get("key").and_then(Value::as_str).map(|key| {
                                let below = o.get("below_h").and_then(Value::as_bool);
                                (key.to_string(), below.unwrap_or(false))
                            })
                        }
                        _ => None,
                    };
                    match entry {
                        Some(e) if !track.iter().any(|(t, _)| *t == e.0) => track.push(e),
                        _ => {
                            return Err(format!(
                                "\"track\": {k} must be a \"<component>.<variable>\" or \
                                 {{\"key\": \"<component>.<variable>\", \"below_h\": true}} \
                                 (each key once)"
                            ))
                        }
                    }
                }
            }
            Some(t) => return Err(format!("\"track\" = {t} must be a list of keys")),
        }
        let base = members(obj.get("base"), "\"base\"")?;
        if let Some((key, _)) = base.iter().find(|(k, _)| is_master_key(k)) {
            return Err(format!(
                "base: \"{key}\" is the master's: give it at the top level of the spec"
            ));
        }
        let mut grid = Vec::new();
        for (key, values) in members(obj.get("grid"), "\"grid\"")? {
            let values = values
                .as_array()
                .filter(|a| !a.is_empty())
                .ok_or_else(|| format!("grid \"{key}\" must be a non-empty list of values"))?
                .clone();
            grid.push((key, values));
        }
        let cases = match obj.get("cases") {
            None => vec![Vec::new()],
            Some(Json::Array(list)) if !list.is_empty() => list
                .iter()
                .enumerate()
                .map(|(i, c)| members(Some(c), &format!("cases[{i}]")))
                .collect::<Result<_, _>>()?,
            Some(_) => return Err("\"cases\" must be a non-empty list of objects".into()),
        };
        let mut key_names: Vec<String> = grid.iter().map(|(k, _)| k.clone()).collect();
        for case in &cases {
            for (key, _) in case {
                if !key_names.contains(key) {
                    key_names.push(key.clone());
                } else if grid.iter().any(|(g, _)| g == key) {
                    return Err(format!("\"{key}\" is both a grid key and a case key"));
                }
            }
        }
        Ok(Spec {
            controller: path("controller")?,
            plant: path("plant")?,
            h,
            coupling,
            t_end,
            record_dt,
            windows,
            key_names,
            master,
            track,
            base,
            grid,
            cases,
        })
    }

    /// The `track` keys resolved against the FMUs' variables (Real variables only).
    pub fn tracked(
        &self,
        controller: &ModelVariables,
        plant: &ModelVariables,
    ) -> Result<Vec<Tracked>, String> {
        self.track
            .iter()
            .map(|(key, below_h)| {
                let (component, vars, name) =
                    component_of(key, controller, plant).map_err(|e| format!("track: {e}"))?;
                let value_reference = vars
                    .real_vr(name)
                    .map_err(|e| format!("track: \"{key}\": {e}"))?;
                Ok(Tracked {
                    key: key.clone(),
                    component,
                    value_reference,
                    below_h: *below_h,
                })
            })
            .collect()
    }

    /// Number of runs: product of the grid sizes times the number of cases.
    pub fn run_count(&self) -> usize {
        self.grid.iter().map(|(_, v)| v.len()).product::<usize>() * self.cases.len()
    }

    /// Every run, each key checked against the FMUs' variables; the first error names
    /// the key (and the value) that is refused.
    pub fn runs(
        &self,
        controller: &ModelVariables,
        plant: &ModelVariables,
    ) -> Result<Vec<Run>, String> {
        let resolve =
            |key: &str, value: &Value, what: &str| -> Result<(Resolved, String), String> {
                resolve_key(key, value, controller, plant).map_err(|e| format!("{what}: {e}"))
            };
        let base: Vec<Setting> = self
            .base
            .iter()
            .map(|(k, v)| {
                resolve(k, v, "base").map(|(s, _)| match s {
                    Resolved::Fmu(s) => s,
                    _ => unreachable!("master keys are refused in base by Spec::parse"),
                })
            })
            .collect::<Result<_, _>>()?;
        let grid: Vec<Vec<(Resolved, String)>> = self
            .grid
            .iter()
            .map(|(k, values)| {
                values
                    .iter()
                    .map(|v| resolve(k, v, "grid"))
                    .collect::<Result<Vec<_>, _>>()
            })
            .collect::<Result<_, _>>()?;
        let cases: Vec<Vec<(usize, Resolved, String)>> = self
            .cases
            .iter()
            .enumerate()
            .map(|(i, case)| {
                case.iter()
                    .map(|(k, v)| {
                        let column = self.key_names.iter().position(|n| n == k).unwrap();
                        resolve(k, v, &format!("cases[{i}]")).map(|(s, text)| (column, s, text))
                    })
                    .collect::<Result<Vec<_>, _>>()
            })
            .collect::<Result<_, _>>()?;
        let mut runs = Vec::with_capacity(self.run_count());
        let grid_points: usize = grid.iter().map(Vec::len).product();
        for point in 0..grid_points {
            // Mixed-radix digits of `point`, the last grid key fastest.
            let mut digits = vec![0; grid.len()];
            let mut rest = point;
            for (d, values) in digits.iter_mut().zip(&grid).rev() {
                *d = rest % values.len();
                rest /= values.len();
            }
            for case in &cases {
                let mut settings = base.clone();
                let mut key_values = vec![String::new(); self.key_names.len()];
                let (mut h, mut t_end, mut record_dt) = (self.h, self.t_end, self.record_dt);
                let mut master = self.master.clone();
                let mut apply = |r: &Resolved| match r {
                    Resolved::Fmu(s) => settings.push(s.clone()),
                    Resolved::Step(x) => h = *x,
                    Resolved::End(x) => t_end = *x,
                    Resolved::Record(x) => record_dt = *x,
                    Resolved::Master(o) => master.apply(o),
                };
                for (column, (d, values)) in digits.iter().zip(&grid).enumerate() {
                    apply(&values[*d].0);
                    key_values[column] = values[*d].1.clone();
                }
                for (column, r, text) in case {
                    apply(r);
                    key_values[*column] = text.clone();
                }
                let id = runs.len();
                let what = |e: String| format!("run {id} (h = {h}, T = {t_end}): {e}");
                let steps = whole_multiple(t_end, h, "h").map_err(what)?;
                let record_every =
                    whole_multiple(record_dt, h, "h does not divide record_dt").map_err(what)?;
                runs.push(Run {
                    id,
                    key_values,
                    settings,
                    h,
                    steps,
                    record_every,
                    master,
                });
            }
        }
        Ok(runs)
    }
}

/// A grid or case key: the master's `h` or `T`, or a component's variable.
fn resolve_key(
    key: &str,
    value: &Value,
    controller: &ModelVariables,
    plant: &ModelVariables,
) -> Result<(Resolved, String), String> {
    if is_master_key(key) && !STEP_KEYS.contains(&key) {
        return Ok((
            Resolved::Master(master_option(key, value)?),
            value.to_string(),
        ));
    }
    if STEP_KEYS.contains(&key) {
        let x = value
            .as_f64()
            .filter(|x| x.is_finite() && *x > 0.0)
            .ok_or_else(|| format!("\"{key}\" = {value} must be a positive number"))?;
        let r = match key {
            "h" => Resolved::Step(x),
            "T" => Resolved::End(x),
            _ => Resolved::Record(x),
        };
        return Ok((r, value.to_string()));
    }
    resolve(key, value, controller, plant).map(|(s, text)| (Resolved::Fmu(s), text))
}

/// The component, its variables and the variable name of `<component>.<variable>`.
fn component_of<'a, 'k>(
    key: &'k str,
    controller: &'a ModelVariables,
    plant: &'a ModelVariables,
) -> Result<(Component, &'a ModelVariables, &'k str), String> {
    match key.split_once('.') {
        Some(("controller", name)) => Ok((Component::Controller, controller, name)),
        Some(("plant", name)) => Ok((Component::Plant, plant, name)),
        _ => Err(format!(
            "key \"{key}\" must be \"controller.<variable>\" or \"plant.<variable>\""
        )),
    }
}

/// `<component>.<variable>` = value, checked against the component's variables.
fn resolve(
    key: &str,
    value: &Value,
    controller: &ModelVariables,
    plant: &ModelVariables,
) -> Result<(Setting, String), String> {
    let (component, vars, name) = component_of(key, controller, plant)?;
    let var = vars
        .get(name)
        .ok_or_else(|| format!("\"{key}\": {} has no variable \"{name}\"", vars.model_name))?;
    if !matches!(var.causality.as_str(), "parameter" | "input") {
        return Err(format!(
            "\"{key}\": {name} is a {} of {}, only parameters and inputs can be set",
            var.causality, vars.model_name
        ));
    }
    let out_of_range = |x: f64| -> Option<String> {
        match (var.min, var.max) {
            (Some(lo), _) if x < lo => Some(format!("below its min {lo}")),
            (_, Some(hi)) if x > hi => Some(format!("above its max {hi}")),
            _ => None,
        }
    };
    let set = match (var.var_type, value) {
        (VarType::Real, Value::Number(n)) => {
            let x = n.as_f64().unwrap();
            if let Some(why) = out_of_range(x) {
                return Err(format!("\"{key}\" = {n} is {why}"));
            }
            SetValue::Real(x)
        }
        (VarType::Integer, Value::Number(n)) => {
            let i = integer(n).ok_or_else(|| format!("\"{key}\" = {n} must be an integer"))?;
            if let Some(why) = out_of_range(f64::from(i)) {
                return Err(format!("\"{key}\" = {n} is {why}"));
            }
            SetValue::Integer(i)
        }
        (VarType::Boolean, Value::Bool(b)) => SetValue::Boolean(*b),
        (t, v) => {
            return Err(format!(
                "\"{key}\" = {v}: {name} is a {t:?} variable of {}",
                vars.model_name
            ))
        }
    };
    Ok((
        Setting {
            component,
            value_reference: var.value_reference,
            value: set,
        },
        value.to_string(),
    ))
}

fn integer(n: &Number) -> Option<i32> {
    if let Some(i) = n.as_i64() {
        return i32::try_from(i).ok();
    }
    let x = n.as_f64()?;
    (x.fract() == 0.0 && x.abs() <= f64::from(i32::MAX)).then_some(x as i32)
}

/// Parses `--runs 0,3,5-9` into run ids, each < `count`.
pub fn parse_run_ids(text: &str, count: usize) -> Result<Vec<usize>, String> {
    let mut ids = Vec::new();
    let mut seen = HashSet::new();
    for part in text.split(',').filter(|p| !p.is_empty()) {
        let bad = || format!("--runs: \"{part}\" is not a run id or range a-b");
        let (lo, hi) = match part.split_once('-') {
            Some((a, b)) => (a.parse().map_err(|_| bad())?, b.parse().map_err(|_| bad())?),
            None => {
                let i: usize = part.parse().map_err(|_| bad())?;
                (i, i)
            }
        };
        for id in lo..=hi {
            if id >= count {
                return Err(format!(
                    "--runs: run {id} does not exist (the spec has {count} runs)"
                ));
            }
            if seen.insert(id) {
                ids.push(id);
            }
        }
    }
    Ok(ids)
}
