//! The variable table: one `VarSpec` per scalar or array variable of a model. It is the
//! single source of every variable's name, value reference, type, unit, causality,
//! variability and start value: `modelDescription.xml` is generated from it, and the
//! shared layer checks every get and set against it.
//!
//! A table is either a `const` (the paper's models) or built at instantiation by a
//! [`TableBuilder`], which computes the value references and returns a typed handle per
//! variable (the models generated from a robot description, whose sizes, names and start
//! values depend on the robot). Names, descriptions and start values are therefore
//! `Cow<'static, _>`: borrowed in a const table, owned in a built one.

use std::borrow::Cow;

/// `causality` attribute (FMI 2.0.5 §2.2.7).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
    Local,
}

/// `variability` attribute (FMI 2.0.5 §2.2.7).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

/// `initial` attribute (FMI 2.0.5 §2.2.7).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Calculated,
}

/// What an output depends on at a communication point and in initialization mode, for
/// `<ModelStructure>` (FMI 2.0.5 §2.2.8). Outputs change only in `fmi2DoStep` and, in
/// initialization mode, on every set (`Model::initial_outputs`); a set of an input at a
/// communication point changes no output before the next step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dependence {
    /// Computed from the inputs the step samples (the controller's u = f(θ, x, ...) held
    /// over the step, the plant's torque KT u): listed as depending on every input, the
    /// order a master must keep (set the inputs, then step, then read).
    Inputs,
    /// A state, or a function of the state and parameters only (the plant's θ, x, the
    /// estimates ϕ̂): depends on no input (`dependencies=""`), so that connecting it to
    /// an input of another FMU whose output feeds back makes no algebraic loop.
    State,
}

/// The base type of a variable and what goes with it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A Real with a unit declared in [`UNITS`].
    Real { unit: &'static str },
    /// One of the items of the named [`EnumerationType`]: declared in the model
    /// description as an Integer with min = 1 and max = the number of items (see
    /// `description.rs` for why), read and written as fmi2Integer, checked on set.
    Enumeration { type_name: &'static str },
    /// A Boolean.
    Boolean,
}

/// Base type of the value-reference space a variable lives in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BaseType {
    Real,
    Integer,
    Boolean,
}

/// FMI 3 value references (FMI 3.0 §2.4.7: unique over all variables), from the table
/// alone: 0 is the independent variable `time`, the table's entry `k` (0-based) is `k + 1`.
/// Defined here, beside the table, and re-exported by `crate::fmi3::variables`, so that the
/// documentation page of either archive (src/fmi2/documentation.rs) can name them.
pub const FMI3_TIME_VR: u32 = 0;

/// The FMI 3 value reference of the table's entry `index` ([`FMI3_TIME_VR`]).
pub const fn fmi3_value_reference(index: usize) -> u32 {
    index as u32 + 1
}

/// The table index of an FMI 3 value reference (the inverse of
/// [`fmi3_value_reference`]); `time` gives `usize::MAX`, which no table has.
pub const fn fmi3_entry(vr: u32) -> usize {
    (vr as usize).wrapping_sub(1)
}

impl Kind {
    /// Which value-reference space (and which fmi2Get/Set family) the variable uses.
    pub const fn base_type(&self) -> BaseType {
        match self {
            Kind::Real { .. } => BaseType::Real,
            Kind::Enumeration { .. } => BaseType::Integer,
            Kind::Boolean => BaseType::Boolean,
        }
    }
}

/// Start values, one per element, or a single value used for every element.
#[derive(Clone, Debug, PartialEq)]
pub enum Start {
    None,
    Real(Cow<'static, [f64]>),
    Integer(Cow<'static, [i32]>),
    Boolean(Cow<'static, [bool]>),
}

/// One scalar variable (`len == 1`, named `name`) or an array of `len` scalars named
/// `name[1]` .. `name[len]` with consecutive value references starting at `vr`.
#[derive(Clone, Debug, PartialEq)]
pub struct VarSpec {
    pub name: Cow<'static, str>,
    pub len: usize,
    pub vr: u32,
    pub kind: Kind,
    pub causality: Causality,
    pub variability: Variability,
    pub start: Start,
    pub description: Cow<'static, str>,
    /// For an output: what it depends on (`<ModelStructure>`); ignored otherwise.
    pub dependence: Dependence,
}

impl VarSpec {
    /// A fixed Real parameter (`initial="exact"`).
    pub const fn parameter(
        name: &'static str,
        len: usize,
        vr: u32,
        unit: &'static str,
        start: &'static [f64],
        description: &'static str,
    ) -> Self {
        VarSpec {
            name: Cow::Borrowed(name),
            len,
            vr,
            kind: Kind::Real { unit },
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            start: Start::Real(Cow::Borrowed(start)),
            description: Cow::Borrowed(description),
            dependence: Dependence::Inputs,
        }
    }

    /// A fixed Enumeration parameter.
    pub const fn enum_parameter(
        name: &'static str,
        vr: u32,
        type_name: &'static str,
        start: i32,
        description: &'static str,
    ) -> Self {
        VarSpec {
            name: Cow::Borrowed(name),
            len: 1,
            vr,
            kind: Kind::Enumeration { type_name },
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            start: Start::Integer(Cow::Borrowed(match start {
                1 => &[1],
                2 => &[2],
                3 => &[3],
                _ => &[0],
            })),
            description: Cow::Borrowed(description),
            dependence: Dependence::Inputs,
        }
    }

    /// A continuous Real input with a start value (inputs need one, §2.2.7).
    pub const fn input(
        name: &'static str,
        len: usize,
        vr: u32,
        unit: &'static str,
        start: &'static [f64],
        description: &'static str,
    ) -> Self {
        VarSpec {
            name: Cow::Borrowed(name),
            len,
            vr,
            kind: Kind::Real { unit },
            causality: Causality::Input,
            variability: Variability::Continuous,
            start: Start::Real(Cow::Borrowed(start)),
            description: Cow::Borrowed(description),
            dependence: Dependence::Inputs,
        }
    }

    /// A continuous Real output, `initial="calculated"` (no start value).
    pub const fn output(
        name: &'static str,
        len: usize,
        vr: u32,
        unit: &'static str,
        description: &'static str,
    ) -> Self {
        VarSpec {
            name: Cow::Borrowed(name),
            len,
            vr,
            kind: Kind::Real { unit },
            causality: Causality::Output,
            variability: Variability::Continuous,
            start: Start::None,
            description: Cow::Borrowed(description),
            dependence: Dependence::Inputs,
        }
    }

    /// The `initial` attribute implied by causality (§2.2.7 table).
    pub const fn initial(&self) -> Option<Initial> {
        match self.causality {
            Causality::Parameter => Some(Initial::Exact),
            Causality::Output | Causality::Local => Some(Initial::Calculated),
            Causality::Input => None,
        }
    }

    /// Name of element `i` (0-based) as it appears in the model description.
    pub fn element_name(&self, i: usize) -> String {
        if self.len == 1 {
            self.name.to_string()
        } else {
            format!("{}[{}]", self.name, i + 1)
        }
    }

    /// Start value of element `i` as a Real, if the variable is a Real with a start.
    pub fn real_start(&self, i: usize) -> Option<f64> {
        match &self.start {
            Start::Real(v) if v.len() == 1 => Some(v[0]),
            Start::Real(v) => v.get(i).copied(),
            _ => None,
        }
    }

    /// Start value of element `i` as an Integer (Enumerations too).
    pub fn integer_start(&self, i: usize) -> Option<i32> {
        match &self.start {
            Start::Integer(v) if v.len() == 1 => Some(v[0]),
            Start::Integer(v) => v.get(i).copied(),
            _ => None,
        }
    }

    /// Start value of element `i` as a Boolean.
    pub fn boolean_start(&self, i: usize) -> Option<bool> {
        match &self.start {
            Start::Boolean(v) if v.len() == 1 => Some(v[0]),
            Start::Boolean(v) => v.get(i).copied(),
            _ => None,
        }
    }
}

/// One item of an Enumeration type; the value of the first item is 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EnumerationItem {
    pub name: &'static str,
    pub description: &'static str,
}

/// An `<Enumeration>` type definition.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EnumerationType {
    pub name: &'static str,
    pub items: &'static [EnumerationItem],
}

impl EnumerationType {
    /// The type named `name` among `types`.
    pub fn find<'a>(types: &'a [EnumerationType], name: &str) -> Option<&'a EnumerationType> {
        types.iter().find(|e| e.name == name)
    }

    /// "1 = first, 2 = second, ...", for log messages and documentation.
    pub fn item_list(&self) -> String {
        self.items
            .iter()
            .enumerate()
            .map(|(i, item)| format!("{} = {}", i + 1, item.name))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// A unit and its SI base-unit exponents [kg, m, s, A, rad] (FMI 2.0.5 §2.2.2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnitDef {
    pub name: &'static str,
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub a: i32,
    pub rad: i32,
}

const fn unit(name: &'static str, kg: i32, m: i32, s: i32, a: i32, rad: i32) -> UnitDef {
    UnitDef {
        name,
        kg,
        m,
        s,
        a,
        rad,
    }
}

/// Every unit a model of this project may use.
pub const UNITS: &[UnitDef] = &[
    unit("1", 0, 0, 0, 0, 0),
    unit("s", 0, 0, 1, 0, 0),
    unit("1/s", 0, 0, -1, 0, 0),
    unit("m", 0, 1, 0, 0, 0),
    unit("m2", 0, 2, 0, 0, 0),
    unit("m/s", 0, 1, -1, 0, 0),
    unit("m/s2", 0, 1, -2, 0, 0),
    unit("rad", 0, 0, 0, 0, 1),
    unit("rad/s", 0, 0, -1, 0, 1),
    unit("rad/s2", 0, 0, -2, 0, 1),
    unit("1/rad", 0, 0, 0, 0, -1),
    unit("A", 0, 0, 0, 1, 0),
    unit("N.m", 1, 2, -2, 0, 0),
    unit("N.m/A", 1, 2, -2, -1, 0),
    // Joint-space quantities of prismatic joints (src/models/robot_plant.rs).
    unit("N", 1, 1, -2, 0, 0),
    unit("N/A", 1, 1, -2, -1, 0),
    unit("N.m.s/rad", 1, 2, -1, 0, -1),
    unit("N.s/m", 1, 0, -1, 0, 0),
    unit("N/m", 1, 0, -2, 0, 0),
    unit("kg.m2", 1, 2, 0, 0, 0),
    unit("kg.m2.s2/rad2", 1, 2, 2, 0, -2),
    unit("1/(N.m.rad)", -1, -2, 2, 0, -1),
    // The controllers generated from a robot description (src/models/robot_controller.rs).
    unit("m3", 0, 3, 0, 0, 0),
    unit("kg", 1, 0, 0, 0, 0),
    unit("kg.m", 1, 1, 0, 0, 0),
    unit("kg.s2/(m2.rad2)", 1, -2, 2, 0, -2),
    unit("kg.s2/rad2", 1, 0, 2, 0, -2),
    // The gain of (25) on a joint's viscous friction estimate (issue 22): revolute, prismatic.
    unit("N.m.s2/rad3", 1, 2, 0, 0, -3),
    unit("N.s2/m3", 1, -2, 0, 0, 0),
    // The normalisation c of the kinematic adaptation (src/robust.rs, issue 18).
    unit("s2/rad2", 0, 0, 2, 0, -2),
];

/// Looks a unit up in [`UNITS`].
pub fn unit_def(name: &str) -> Option<&'static UnitDef> {
    UNITS.iter().find(|u| u.name == name)
}

/// Checks a variable table for the mistakes the type system cannot catch: duplicate
/// names, value references that overlap or leave holes, unknown units or enumeration
/// types, start values of the wrong length or for the wrong causality.
pub fn check_table(variables: &[VarSpec], enumerations: &[EnumerationType]) -> Result<(), String> {
    let mut names = std::collections::HashSet::new();
    for base in [BaseType::Real, BaseType::Integer, BaseType::Boolean] {
        let mut taken: Vec<(u32, &str)> = Vec::new();
        for v in variables.iter().filter(|v| v.kind.base_type() == base) {
            for i in 0..v.len {
                taken.push((v.vr + i as u32, &*v.name));
            }
        }
        taken.sort();
        for (expected, (vr, name)) in taken.iter().enumerate() {
            if *vr as usize != expected {
                return Err(format!(
                    "{base:?} value references must be 0..n without holes or overlaps: \
                     {name} has {vr}, expected {expected}"
                ));
            }
        }
    }
    for v in variables {
        if v.len == 0 {
            return Err(format!("{}: len must be >= 1", v.name));
        }
        for i in 0..v.len {
            if !names.insert(v.element_name(i)) {
                return Err(format!("duplicate variable name {}", v.element_name(i)));
            }
        }
        let start_len = match &v.start {
            Start::None => None,
            Start::Real(s) => Some(s.len()),
            Start::Integer(s) => Some(s.len()),
            Start::Boolean(s) => Some(s.len()),
        };
        match (v.causality, start_len) {
            (Causality::Output | Causality::Local, Some(_)) => {
                return Err(format!("{}: a calculated variable has no start", v.name))
            }
            (Causality::Parameter | Causality::Input, None) => {
                return Err(format!("{}: parameters and inputs need a start", v.name))
            }
            (_, Some(n)) if n != 1 && n != v.len => {
                return Err(format!(
                    "{}: {n} start values for {} elements",
                    v.name, v.len
                ))
            }
            _ => {}
        }
        match (v.kind, &v.start) {
            (Kind::Real { unit }, start) => {
                if unit_def(unit).is_none() {
                    return Err(format!("{}: unit {unit:?} is not in UNITS", v.name));
                }
                if let Start::Real(s) = start {
                    // ±∞ is a valid xs:double (INF, -INF), but importers built on a C
                    // library that reads numbers with the old msvcrt sscanf (FMI Library
                    // under mingw) refuse it, and OMSimulator logs an error for each: an
                    // option that is off by default says so with a finite value.
                    if s.iter().any(|x| !x.is_finite()) {
                        return Err(format!(
                            "{}: start values must be finite (an option that is off by \
                             default says so with a finite value, e.g. 0)",
                            v.name
                        ));
                    }
                } else if *start != Start::None {
                    return Err(format!("{}: a Real needs Real start values", v.name));
                }
            }
            (Kind::Enumeration { type_name }, start) => {
                let Some(e) = enumerations.iter().find(|e| e.name == type_name) else {
                    return Err(format!(
                        "{}: enumeration type {type_name} is not declared",
                        v.name
                    ));
                };
                let Start::Integer(s) = start else {
                    return Err(format!(
                        "{}: an Enumeration needs Integer start values",
                        v.name
                    ));
                };
                if s.iter().any(|&x| x < 1 || x as usize > e.items.len()) {
                    return Err(format!("{}: start is not an item of {type_name}", v.name));
                }
            }
            (Kind::Boolean, start) => {
                if !matches!(start, Start::Boolean(_) | Start::None) {
                    return Err(format!("{}: a Boolean needs Boolean start values", v.name));
                }
            }
        }
    }
    Ok(())
}

/// A handle to an array (or scalar, `len == 1`) of Reals: its first value reference and
/// length. Returned by [`TableBuilder`], used with [`Store`](super::model::Store).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Reals {
    pub vr: u32,
    pub len: usize,
}

impl Reals {
    /// The value reference of element `i` (0-based).
    pub fn at(self, i: usize) -> u32 {
        debug_assert!(i < self.len);
        self.vr + i as u32
    }
}

/// A handle to an Enumeration (an fmi2Integer).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Integer {
    pub vr: u32,
}

/// A Rust enum offered as an FMU option: an Enumeration type whose items are the enum's
/// variants in [`VARIANTS`](OptionEnum::VARIANTS) order, numbered from 1, so that the
/// integer an option takes in the FMU and the variant the model sees come from one list.
pub trait OptionEnum: Copy + PartialEq + 'static {
    /// The Enumeration type's name.
    const TYPE_NAME: &'static str;
    /// Every variant, in item order.
    const VARIANTS: &'static [Self];
    /// The item of each variant (name and description), in the same order.
    const ITEMS: &'static [EnumerationItem];

    /// The `<Enumeration>` type.
    fn enumeration() -> EnumerationType {
        debug_assert_eq!(Self::VARIANTS.len(), Self::ITEMS.len());
        EnumerationType {
            name: Self::TYPE_NAME,
            items: Self::ITEMS,
        }
    }

    /// The 1-based item number of a variant.
    fn to_item(self) -> i32 {
        Self::VARIANTS
            .iter()
            .position(|&v| v == self)
            .map_or(0, |i| i as i32 + 1)
    }

    /// The variant of item number `item` (1-based), if there is one.
    fn from_item(item: i32) -> Option<Self> {
        usize::try_from(item)
            .ok()
            .and_then(|i| i.checked_sub(1))
            .and_then(|i| Self::VARIANTS.get(i).copied())
    }
}

/// A handle to an option (an Enumeration parameter whose items are the variants of `E`).
#[derive(Debug, PartialEq, Eq)]
pub struct Choice<E> {
    pub vr: u32,
    variant: std::marker::PhantomData<E>,
}

impl<E> Clone for Choice<E> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<E> Copy for Choice<E> {}

impl<E> Choice<E> {
    /// A handle at value reference `vr` (for a model's placeholder before its table exists;
    /// tables make handles with [`TableBuilder::option`]).
    pub(crate) const fn at(vr: u32) -> Self {
        Choice {
            vr,
            variant: std::marker::PhantomData,
        }
    }
}

/// Builds a variable table in declaration order, computing each variable's value
/// references (consecutive within each base type, from 0) and returning a typed handle,
/// so that a model's variables are declared once.
#[derive(Debug, Default)]
pub struct TableBuilder {
    variables: Vec<VarSpec>,
    next_real: u32,
    next_integer: u32,
}

impl TableBuilder {
    pub fn new() -> Self {
        Self::default()
    }

    fn push_real(
        &mut self,
        name: impl Into<Cow<'static, str>>,
        len: usize,
        unit: &'static str,
        causality: Causality,
        start: Start,
        description: impl Into<Cow<'static, str>>,
    ) -> Reals {
        let vr = self.next_real;
        self.next_real += len as u32;
        self.variables.push(VarSpec {
            name: name.into(),
            len,
            vr,
            kind: Kind::Real { unit },
            causality,
            variability: match causality {
                Causality::Parameter => Variability::Fixed,
                _ => Variability::Continuous,
            },
            start,
            description: description.into(),
            dependence: Dependence::Inputs,
        });
        Reals { vr, len }
    }

    /// A continuous Real input with start values (one, or one per element).
    pub fn input(
        &mut self,
        name: impl Into<Cow<'static, str>>,
        len: usize,
        unit: &'static str,
        start: impl Into<Cow<'static, [f64]>>,
        description: impl Into<Cow<'static, str>>,
    ) -> Reals {
        let start = Start::Real(start.into());
        self.push_real(name, len, unit, Causality::Input, start, description)
    }

    /// A continuous Real output (`initial="calculated"`) computed from the inputs the step
    /// samples ([`Dependence::Inputs`]).
    pub fn output(
        &mut self,
        name: impl Into<Cow<'static, str>>,
        len: usize,
        unit: &'static str,
        description: impl Into<Cow<'static, str>>,
    ) -> Reals {
        self.push_real(name, len, unit, Causality::Output, Start::None, description)
    }

    /// A continuous Real output that is a state or a function of the state and the
    /// parameters, and so depends on no input ([`Dependence::State`]).
    pub fn state_output(
        &mut self,
        name: impl Into<Cow<'static, str>>,
        len: usize,
        unit: &'static str,
        description: impl Into<Cow<'static, str>>,
    ) -> Reals {
        let vars = self.output(name, len, unit, description);
        self.variables.last_mut().expect("just pushed").dependence = Dependence::State;
        vars
    }

    /// A fixed Real parameter with start values (one, or one per element).
    pub fn parameter(
        &mut self,
        name: impl Into<Cow<'static, str>>,
        len: usize,
        unit: &'static str,
        start: impl Into<Cow<'static, [f64]>>,
        description: impl Into<Cow<'static, str>>,
    ) -> Reals {
        let start = Start::Real(start.into());
        self.push_real(name, len, unit, Causality::Parameter, start, description)
    }

    /// A tunable Real parameter (settable between steps) with start values.
    pub fn tunable_parameter(
        &mut self,
        name: impl Into<Cow<'static, str>>,
        len: usize,
        unit: &'static str,
        start: impl Into<Cow<'static, [f64]>>,
        description: impl Into<Cow<'static, str>>,
    ) -> Reals {
        let vars = self.parameter(name, len, unit, start, description);
        self.variables.last_mut().expect("just pushed").variability = Variability::Tunable;
        vars
    }

    /// A continuous Real local (a diagnostic to read, not a signal to connect).
    pub fn local(
        &mut self,
        name: impl Into<Cow<'static, str>>,
        len: usize,
        unit: &'static str,
        description: impl Into<Cow<'static, str>>,
    ) -> Reals {
        self.push_real(name, len, unit, Causality::Local, Start::None, description)
    }

    /// A fixed Enumeration parameter of the type `type_name`, starting at item `start`
    /// (1-based).
    pub fn enum_parameter(
        &mut self,
        name: impl Into<Cow<'static, str>>,
        type_name: &'static str,
        start: i32,
        description: impl Into<Cow<'static, str>>,
    ) -> Integer {
        let vr = self.next_integer;
        self.next_integer += 1;
        self.variables.push(VarSpec {
            name: name.into(),
            len: 1,
            vr,
            kind: Kind::Enumeration { type_name },
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            start: Start::Integer(Cow::Owned(vec![start])),
            description: description.into(),
            dependence: Dependence::Inputs,
        });
        Integer { vr }
    }

    /// A fixed option parameter: an Enumeration whose items are the variants of `E`,
    /// starting at `start`.
    pub fn option<E: OptionEnum>(
        &mut self,
        name: impl Into<Cow<'static, str>>,
        start: E,
        description: impl Into<Cow<'static, str>>,
    ) -> Choice<E> {
        let Integer { vr } = self.enum_parameter(name, E::TYPE_NAME, start.to_item(), description);
        Choice::at(vr)
    }

    /// The table, in declaration order.
    pub fn finish(self) -> Vec<VarSpec> {
        self.variables
    }
}

#[cfg(test)]
mod builder_tests {
    use super::*;

    #[derive(Clone, Copy, Debug, PartialEq)]
    enum Fruit {
        Apple,
        Pear,
    }

    impl OptionEnum for Fruit {
        const TYPE_NAME: &'static str = "Fruit";
        const VARIANTS: &'static [Self] = &[Fruit::Apple, Fruit::Pear];
        const ITEMS: &'static [EnumerationItem] = &[
            EnumerationItem {
                name: "apple",
                description: "",
            },
            EnumerationItem {
                name: "pear",
                description: "",
            },
        ];
    }

    #[test]
    fn an_option_numbers_the_variants_from_one() {
        assert_eq!((Fruit::Apple.to_item(), Fruit::Pear.to_item()), (1, 2));
        assert_eq!(Fruit::from_item(2), Some(Fruit::Pear));
        for bad in [0, 3, -1, i32::MIN] {
            assert_eq!(Fruit::from_item(bad), None);
        }
        let mut t = TableBuilder::new();
        let first = t.enum_parameter("n", "Fruit", 1, "");
        let fruit = t.option("fruit", Fruit::Pear, "which");
        assert_eq!((first.vr, fruit.vr), (0, 1));
        let table = t.finish();
        assert_eq!(table[1].integer_start(0), Some(2));
        check_table(&table, &[Fruit::enumeration()]).unwrap();
    }

    #[test]
    fn builder_numbers_each_base_type_from_zero_without_holes() {
        let mut t = TableBuilder::new();
        let a = t.input("a", 3, "m", vec![1.0, 2.0, 3.0], "a");
        let law = t.enum_parameter("law", "Law", 2, "law");
        let b = t.output("b", 2, "A", "b");
        let c = t.parameter("c", 1, "s", &[0.5][..], "c");
        let other = t.enum_parameter("other", "Law", 1, "other");
        assert_eq!(
            (a, b, c),
            (
                Reals { vr: 0, len: 3 },
                Reals { vr: 3, len: 2 },
                Reals { vr: 5, len: 1 }
            )
        );
        assert_eq!((law.vr, other.vr), (0, 1));
        let table = t.finish();
        let law_type = EnumerationType {
            name: "Law",
            items: &[
                EnumerationItem {
                    name: "x",
                    description: "",
                },
                EnumerationItem {
                    name: "y",
                    description: "",
                },
            ],
        };
        check_table(&table, &[law_type]).unwrap();
        assert_eq!(table[0].real_start(2), Some(3.0));
        assert_eq!(table[1].integer_start(0), Some(2));
        assert_eq!(table[3].variability, Variability::Fixed);
        assert_eq!(table[2].initial(), Some(Initial::Calculated));
    }
}
