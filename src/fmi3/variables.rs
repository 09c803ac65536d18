//! The FMI 3 view of a variable table: one FMI 3 variable per [`VarSpec`], an array of
//! `len` elements where the FMI 2 description has the scalars `name[1]` .. `name[len]`.
//!
//! Value references: FMI 3 wants them unique over all variables (FMI 3.0 §2.4.7), FMI 2
//! only within a base type, so they cannot be the FMI 2 ones. Value reference 0 is the
//! independent variable `time`; the table's entry `k` (0-based) has value reference
//! `k + 1`. Both follow from the table alone: no second list to keep in step.

use crate::fmi2::model::ModelInfo;
use crate::fmi2::variables::{BaseType, VarSpec};

// The numbering itself lives beside the table (src/fmi2/variables.rs), so that the FMI 2
// layer's documentation page can name FMI 3 value references without an import cycle.
pub use crate::fmi2::variables::{
    fmi3_entry as entry, fmi3_value_reference as value_reference, FMI3_TIME_VR as TIME_VR,
};

/// The table entry behind an FMI 3 value reference (`None` for `time` and unknown ones).
pub fn variable(info: &ModelInfo, vr: u32) -> Option<&VarSpec> {
    if vr == TIME_VR {
        return None;
    }
    info.variables.get(entry(vr))
}

/// Why an FMI 3 get or set of `vrs` with `n_values` values of `base` cannot be done, if
/// it cannot: an unknown value reference, one of another type, or a value count that is
/// not the sum of the variables' sizes (FMI 3.0 §2.2.6.2: `nValues` counts elements).
/// `time` counts as one Real element when `time_allowed`.
pub fn check_request(
    info: &ModelInfo,
    function: &str,
    base: BaseType,
    vrs: &[u32],
    n_values: usize,
    time_allowed: bool,
) -> Result<(), String> {
    let mut elements = 0usize;
    for &vr in vrs {
        if vr == TIME_VR && base == BaseType::Real {
            if !time_allowed {
                return Err(format!(
                    "{function}: time (vr 0) is the independent variable and cannot be set"
                ));
            }
            elements += 1;
            continue;
        }
        let Some(spec) = variable(info, vr) else {
            return Err(format!(
                "{function}: unknown value reference {vr} (no {} variable has it)",
                type_name(base)
            ));
        };
        if spec.kind.base_type() != base {
            return Err(format!(
                "{function}: value reference {vr} is {}, a {} variable, not a {} one",
                spec.name,
                type_name(spec.kind.base_type()),
                type_name(base)
            ));
        }
        elements += spec.len;
    }
    if elements != n_values {
        return Err(format!(
            "{function}: nValues = {n_values}, but the {} value references denote {elements} \
             elements (an array variable counts each of its elements)",
            vrs.len()
        ));
    }
    Ok(())
}

/// The FMI 3 type element of a base type.
pub const fn type_name(base: BaseType) -> &'static str {
    match base {
        BaseType::Real => "Float64",
        BaseType::Integer => "Int32",
        BaseType::Boolean => "Boolean",
    }
}

/// Appends the FMI 2 value references of the scalars of every variable in `vrs` (all of
/// base type `base`, `time` skipped) to `out`, in order.
pub fn expand(info: &ModelInfo, vrs: &[u32], out: &mut Vec<u32>) {
    for &vr in vrs {
        if let Some(spec) = variable(info, vr) {
            out.extend(spec.vr..spec.vr + spec.len as u32);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::plant::Plant;

    #[test]
    fn a_request_counts_the_elements_of_its_arrays() {
        let info = Plant::interface();
        let vr = |name: &str| {
            value_reference(info.variables.iter().position(|v| v.name == name).unwrap())
        };
        let (theta, l1) = (vr("theta"), vr("l1"));
        let f = "fmi3GetFloat64";
        assert_eq!(
            check_request(info, f, BaseType::Real, &[theta, l1], 3, false),
            Ok(())
        );
        assert_eq!(
            check_request(info, f, BaseType::Real, &[TIME_VR, theta], 3, true),
            Ok(())
        );
        assert!(
            check_request(info, f, BaseType::Real, &[theta, l1], 2, false)
                .unwrap_err()
                .contains("nValues = 2, but the 2 value references denote 3 elements")
        );
        assert!(check_request(info, f, BaseType::Real, &[TIME_VR], 1, false)
            .unwrap_err()
            .contains("cannot be set"));
        assert!(
            check_request(info, f, BaseType::Integer, &[theta], 2, false)
                .unwrap_err()
                .contains("theta, a Float64 variable, not a Int32 one")
        );
        let past = value_reference(info.variables.len());
        assert!(check_request(info, f, BaseType::Real, &[past], 1, false)
            .unwrap_err()
            .contains(&format!("unknown value reference {past}")));
        let mut out = Vec::new();
        expand(info, &[l1, TIME_VR, theta], &mut out);
        let spec = variable(info, theta).unwrap();
        let l1_spec = variable(info, l1).unwrap();
        assert_eq!(out, vec![l1_spec.vr, spec.vr, spec.vr + 1]);
    }
}
