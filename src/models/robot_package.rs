//! What `package-fmus --robot` checks before it writes anything: the robot descriptions
//! (the controller's nominal one and the plant's true one, `--plant-robot`), read and
//! validated by [`crate::chain::urdf`], and their structural agreement: the true arm must
//! be the nominal arm with other numbers (offsets, inertias, friction), never another
//! chain, since the controller's parametrization (ϕk, ϕd, one actuator gain per joint) is
//! built from the nominal description.

use crate::chain::urdf::ChainDescription;
use crate::chain::JointKind;

const AXES: [&str; 3] = ["x", "y", "z"];

/// Rotations and axes are structure (they are not parameters of the law): equal to this.
const STRUCTURE_TOLERANCE: f64 = 1e-9;

fn kind_name(kind: JointKind) -> &'static str {
    match kind {
        JointKind::Revolute => "revolute",
        JointKind::Prismatic => "prismatic",
    }
}

/// Checks that `truth` (the plant's description) has the structure of `nominal` (the
/// controller's): the same moving joints in the same order (names, types, axes, origin
/// rotations), the same tip link, and the same non-zero offset components, so that the
/// nominal ϕk names every offset of the true arm. Masses, inertias, friction and the
/// values of the offsets may differ. The error names the joint (or the tip link).
pub fn check_same_structure(
    nominal: &ChainDescription,
    truth: &ChainDescription,
) -> Result<(), String> {
    for i in 0..nominal.joints.len().max(truth.joints.len()) {
        let (a, b) = match (nominal.joints.get(i), truth.joints.get(i)) {
            (Some(a), Some(b)) => (a, b),
            (Some(a), None) => {
                return Err(format!(
                    "moving joint '{}' (number {}) of the nominal description is missing in \
                     the plant's",
                    a.name,
                    i + 1
                ))
            }
            (None, Some(b)) => {
                return Err(format!(
                    "the plant's description has a moving joint '{}' (number {}) that the \
                     nominal description does not have",
                    b.name,
                    i + 1
                ))
            }
            (None, None) => unreachable!(),
        };
        if a.name != b.name {
            return Err(format!(
                "moving joint number {} is '{}' in the nominal description and '{}' in the \
                 plant's",
                i + 1,
                a.name,
                b.name
            ));
        }
        let joint = &a.name;
        if a.kind != b.kind {
            return Err(format!(
                "joint '{joint}' is {} in the nominal description and {} in the plant's",
                kind_name(a.kind),
                kind_name(b.kind)
            ));
        }
        if (a.axis - b.axis).amax() > STRUCTURE_TOLERANCE {
            return Err(format!(
                "joint '{joint}' has axis {:?} in the nominal description and {:?} in the \
                 plant's",
                a.axis.as_slice(),
                b.axis.as_slice()
            ));
        }
        if (a.origin_rotation - b.origin_rotation).amax() > STRUCTURE_TOLERANCE {
            return Err(format!(
                "joint '{joint}' has another origin rotation (rpy) in the plant's description \
                 than in the nominal one"
            ));
        }
        // d_0 (the first joint's origin) is constant and not a parameter; the others are.
        if i > 0 {
            offsets_match(
                &a.origin_translation,
                &b.origin_translation,
                &format!("joint '{joint}'"),
            )?;
        }
    }
    if nominal.tip_link != truth.tip_link {
        return Err(format!(
            "tip link '{}' of the nominal description, '{}' in the plant's",
            nominal.tip_link, truth.tip_link
        ));
    }
    offsets_match(
        &nominal.tip_offset,
        &truth.tip_offset,
        &format!("tip link '{}'", nominal.tip_link),
    )
}

fn offsets_match(
    nominal: &nalgebra::Vector3<f64>,
    truth: &nalgebra::Vector3<f64>,
    what: &str,
) -> Result<(), String> {
    for c in 0..3 {
        if (nominal[c] == 0.0) != (truth[c] == 0.0) {
            return Err(format!(
                "{what}: offset component {} is {} in the nominal description and {} in the \
                 plant's; the kinematic parameters phi_k are the components that are non-zero \
                 in the nominal description, so both must have the same non-zero components",
                AXES[c], nominal[c], truth[c]
            ));
        }
    }
    Ok(())
}

/// A model identifier that is also a portable file name and C identifier prefix.
pub fn check_name(name: &str) -> Result<(), String> {
    let mut chars = name.chars();
    let ok = chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_');
    if ok {
        Ok(())
    } else {
        Err(format!(
            "--name {name:?}: the FMUs' modelIdentifier must be a letter or '_' followed by \
             letters, digits or '_'"
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::urdf::read_description;
    use crate::chain::Task;

    fn puma() -> String {
        std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/robots/puma560_3dof.urdf"
        ))
        .unwrap()
    }

    fn describe(xml: &str) -> ChainDescription {
        read_description(xml, "wrist", Task::Xyz).unwrap()
    }

    #[test]
    fn other_numbers_are_the_same_structure() {
        let a = describe(&puma());
        let b = describe(
            &puma()
                .replace("0.4318 0 0", "0.5 0 0")
                .replace("17.4", "20"),
        );
        check_same_structure(&a, &b).unwrap();
    }

    #[test]
    fn mismatches_name_the_joint() {
        let a = describe(&puma());
        let cases = [
            (
                puma().replace(
                    "<joint name=\"elbow\" type=\"revolute\">",
                    "<joint name=\"elbow\" type=\"prismatic\">",
                ),
                "joint 'elbow' is revolute in the nominal description and prismatic",
            ),
            (
                puma().replace("0.4318 0 0", "0.4318 0.1 0"),
                "joint 'elbow': offset component y",
            ),
            (
                puma().replace(
                    "<origin xyz=\"0 0 0\" rpy=\"1.5707963267948966 0 0\"/>\n    <parent link=\"link1\"/>",
                    "<origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>\n    <parent link=\"link1\"/>",
                ),
                "joint 'shoulder' has another origin rotation",
            ),
            (
                puma().replace("name=\"elbow\"", "name=\"knee\""),
                "moving joint number 3 is 'elbow' in the nominal description and 'knee'",
            ),
        ];
        for (xml, needle) in cases {
            let err = check_same_structure(&a, &describe(&xml)).unwrap_err();
            assert!(err.contains(needle), "{err}\nexpected: {needle}");
        }
    }

    #[test]
    fn names() {
        check_name("Puma3").unwrap();
        check_name("_x1").unwrap();
        for bad in ["", "3dof", "my arm", "a-b", "ä"] {
            assert!(check_name(bad).is_err(), "{bad}");
        }
    }
}
