//! The models behind the FMUs, each a [`Model`](crate::fmi2::model::Model) on the shared
//! FMI layer: a variable table plus `exit_initialization` and `do_step`.

pub mod controller;
pub mod null;
pub mod plant;
pub mod robot_controller;
pub mod robot_package;
pub mod robot_plant;
pub mod robot_resources;

/// The controller inputs that come from the plant and the plant outputs that feed them,
/// by scalar name: the same names on both sides (θ, θ̇, x, ẋ; control-law.md,
/// "Discretisation"; the variables of [`crate::ssp::MEASURED`]).
pub const MEASUREMENTS: [&str; 8] = [
    "theta[1]",
    "theta[2]",
    "theta_dot[1]",
    "theta_dot[2]",
    "x[1]",
    "x[2]",
    "x_dot[1]",
    "x_dot[2]",
];
/// The controller output that drives the plant, and the plant input (same names).
pub const CURRENTS: [&str; 2] = ["u[1]", "u[2]"];

/// Logs a warning when the controller's Ĵ becomes nearly singular, once per episode
/// (`warned` is set until Ĵ recovers); returns whether it warned. Shared by the paper's
/// controller and the controllers of any arm.
pub(crate) fn note_singularity(
    warned: &mut bool,
    damped: bool,
    time: f64,
    log: &mut dyn crate::fmi2::model::Log,
) -> bool {
    use crate::fmi2::model::Category;
    if damped && !*warned {
        *warned = true;
        if log.enabled(Category::Warning) {
            log.warning(&format!(
                "t = {time}: the estimated Jacobian J(theta; phi_k_hat) is nearly singular \
                 (|det| < singularity_threshold); using the damped inverse J^T (J J^T + \
                 threshold I)^-1 until it recovers"
            ));
        }
        return true;
    }
    if !damped {
        *warned = false;
    }
    false
}

#[cfg(test)]
mod tests {
    use super::{controller::Controller, null::NullController, plant::Plant};
    use std::f64::consts::FRAC_PI_6;

    use crate::fmi2::description::model_description;
    use crate::fmi2::model::ModelInfo;
    use crate::fmi2::variables::{check_table, BaseType};
    use crate::paper::CASES;
    use crate::ssp::cases::parameter_set;
    use crate::ssp::Value;

    fn checks(info: &ModelInfo) {
        check_table(&info.variables, &info.enumerations).unwrap();
        // The checked-in model description is the generated one: regenerate it with
        // `scripts/build-fmus --write-descriptions` after changing a variable table.
        let path = format!(
            "{}/modelDescription/{}.xml",
            env!("CARGO_MANIFEST_DIR"),
            info.identifier
        );
        let checked_in = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            checked_in == model_description(info),
            "{path} has drifted from the variable table of {}: run \
             scripts/build-fmus --write-descriptions and review the diff",
            info.identifier
        );
        // And its FMI 3.0 description (docs/fmi3.md), from the same table.
        let path = format!(
            "{}/modelDescription/fmi3/{}.xml",
            env!("CARGO_MANIFEST_DIR"),
            info.identifier
        );
        let checked_in = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            checked_in == crate::fmi3::description::model_description(info),
            "{path} has drifted from the variable table of {}: run \
             scripts/build-fmus --write-descriptions and review the diff",
            info.identifier
        );
    }

    #[test]
    fn controller_table_and_description() {
        checks(Controller::interface());
    }

    #[test]
    fn plant_table_and_description() {
        checks(Plant::interface());
    }

    #[test]
    fn null_table_and_description() {
        checks(NullController::interface());
    }

    /// `<ModelStructure>` says what the code does (docs/design.md, "Model descriptions"):
    /// the plant's measurements and the estimates are states (no input at the same
    /// instant), the null controller's u is constant, the controller's u, e, s and the
    /// plant's torque are computed from the inputs the step samples.
    #[test]
    fn the_model_structures_declare_the_dependencies() {
        use crate::fmi2::description::check_model_structure;
        let xml = |info| model_description(info);
        check_model_structure(
            &xml(Controller::interface()),
            &["phi_k_hat", "phi_d_hat", "phi_a_hat"],
        );
        check_model_structure(
            &xml(Plant::interface()),
            &["theta", "theta_dot", "x", "x_dot"],
        );
        check_model_structure(&xml(NullController::interface()), &["u"]);
    }

    /// The same for the FMUs generated from every robot description in robots/.
    #[test]
    fn the_generated_model_structures_declare_the_dependencies() {
        use crate::chain::Task;
        use crate::fmi2::description::check_model_structure;
        use crate::models::robot_resources::RobotResources;
        for (urdf, tip, task, n) in [
            ("planar_2r_paper.urdf", "tool", Task::Xy, 2),
            ("puma560_3dof.urdf", "wrist", Task::Xyz, 3),
            ("scara_3dof.urdf", "tool", Task::Xyz, 3),
        ] {
            let text =
                std::fs::read_to_string(format!("{}/robots/{urdf}", env!("CARGO_MANIFEST_DIR")))
                    .unwrap();
            let resources = |identifier: &str| RobotResources {
                identifier: identifier.into(),
                tip: tip.into(),
                task,
                urdf: text.clone(),
                phi_k_uncertainty: crate::chain::defaults::DEFAULT_PHI_K_UNCERTAINTY,
                sub_chain: Default::default(),
            };
            let (c, p) = match n {
                2 => (
                    super::robot_controller::model_info::<2>(&resources("RC")).unwrap(),
                    super::robot_plant::model_info::<2>(&resources("RP")).unwrap(),
                ),
                _ => (
                    super::robot_controller::model_info::<3>(&resources("RC")).unwrap(),
                    super::robot_plant::model_info::<3>(&resources("RP")).unwrap(),
                ),
            };
            let estimates: Vec<&str> = c
                .variables
                .iter()
                .filter(|v| {
                    v.name.starts_with("phi_") && v.name.ends_with("hat")
                        || v.name.starts_with("phi_d_hat")
                })
                // A joint array of mixed units is one scalar `name[i]` per joint (the
                // SCARA's friction estimates): the structure check names the array.
                .map(|v| v.name.split('[').next().unwrap())
                .collect();
            assert!(estimates.len() >= 3, "{urdf}: {estimates:?}");
            check_model_structure(&model_description(&c), &estimates);
            // joint-space outputs of mixed joints are scalars theta[1], theta[2], ...
            check_model_structure(
                &model_description(&p),
                &["theta", "theta_dot", "x", "x_dot"],
            );
        }
    }

    #[test]
    fn every_guid_differs() {
        let g = [
            crate::fmi2::guid(Controller::interface()),
            crate::fmi2::guid(Plant::interface()),
            crate::fmi2::guid(NullController::interface()),
        ];
        assert!(g[0] != g[1] && g[1] != g[2] && g[0] != g[2]);
    }

    /// The GUIDs of the checked-in model descriptions: the declaration through the
    /// TableBuilder gives the interface the hand-numbered tables gave, value for value.
    #[test]
    fn the_guids_are_those_of_the_checked_in_descriptions() {
        for info in [
            Controller::interface(),
            Plant::interface(),
            NullController::interface(),
        ] {
            let path = format!(
                "{}/modelDescription/{}.xml",
                env!("CARGO_MANIFEST_DIR"),
                info.identifier
            );
            let xml = std::fs::read_to_string(&path).unwrap();
            assert!(
                xml.contains(&format!("guid=\"{}\"", crate::fmi2::guid(info))),
                "{path}"
            );
        }
    }

    /// The value of each element of a table's variables by scalar name.
    fn start_values(info: &ModelInfo) -> Vec<(String, Value)> {
        let mut out = Vec::new();
        for v in info.variables.iter() {
            for i in 0..v.len {
                let value = match v.kind.base_type() {
                    BaseType::Real => v.real_start(i).map(Value::Real),
                    BaseType::Integer => v.integer_start(i).map(Value::Integer),
                    BaseType::Boolean => None,
                };
                if let Some(value) = value {
                    out.push((v.element_name(i), value));
                }
            }
        }
        out
    }

    /// Every controller parameter of the SSP parameter set `case1` (the canonical case 1,
    /// which tests/python/test_ssp.py checks value for value against the independent
    /// python/ajfmu/cases.py) is the controller's start value, bit for bit. One named
    /// exception: Kp, whose published default 11.2 is one ulp below alpha Kv =
    /// 3.2 * 3.5 = 11.200000000000001 as the cases compute it (only law (41) reads Kp).
    #[test]
    fn the_controller_defaults_are_the_papers_case_1() {
        let case1 = parameter_set(&CASES[0]);
        let defaults = start_values(Controller::interface());
        let mut checked = 0;
        for (component, name, value) in &case1.parameters {
            if *component != crate::ssp::CONTROLLER {
                continue;
            }
            let (_, default) = defaults.iter().find(|(n, _)| n == name).unwrap();
            checked += 1;
            match (name.as_str(), value, default) {
                ("Kp[1]" | "Kp[2]", Value::Real(case), Value::Real(d)) => {
                    assert_eq!((*d, case.to_bits() - d.to_bits()), (11.2, 1), "{name}")
                }
                (_, Value::Real(case), Value::Real(d)) => {
                    assert_eq!(
                        case.to_bits(),
                        d.to_bits(),
                        "{name}: case 1 {case}, default {d}"
                    )
                }
                _ => assert_eq!(value, default, "{name}"),
            }
        }
        // law, reference, velocity_source and 33 Real elements of the gains, initial
        // estimates and circle
        assert_eq!(checked, 36);
    }

    /// The plant's defaults are case 1's arm and KT schedule, but for two named
    /// differences: theta0[2] = FRAC_PI_6 where the cases use pi / 6 (one ulp below, as
    /// cases.py computes it) and max_substep 2.5e-5 s where the canonical runs use 1e-4 s.
    #[test]
    fn the_plant_defaults_are_the_papers_arm() {
        let case1 = parameter_set(&CASES[0]);
        let defaults = start_values(Plant::interface());
        let mut checked = 0;
        for (component, name, value) in &case1.parameters {
            if *component != crate::ssp::PLANT {
                continue;
            }
            let (_, default) = defaults.iter().find(|(n, _)| n == name).unwrap();
            checked += 1;
            match (name.as_str(), value, default) {
                ("theta0[2]", Value::Real(case), Value::Real(d)) => {
                    assert_eq!((*d, d.to_bits() - case.to_bits()), (FRAC_PI_6, 1))
                }
                ("max_substep", Value::Real(case), Value::Real(d)) => {
                    assert_eq!((*case, *d), (1e-4, 2.5e-5))
                }
                (_, Value::Real(case), Value::Real(d)) => {
                    assert_eq!(
                        case.to_bits(),
                        d.to_bits(),
                        "{name}: case 1 {case}, default {d}"
                    )
                }
                _ => assert_eq!(value, default, "{name}"),
            }
        }
        assert_eq!(checked, 22);
    }
}

#[cfg(test)]
mod coupling {
    use super::{controller::Controller, plant::Plant, CURRENTS, MEASUREMENTS};
    use crate::fmi2::description::scalars;
    use crate::fmi2::model::ModelInfo;
    use crate::fmi2::variables::Causality;

    fn names(info: &ModelInfo, of: &[&str], causality: Causality) -> Vec<String> {
        scalars(&info.variables)
            .into_iter()
            .filter(|(_, v, _)| of.contains(&&*v.name))
            .inspect(|(_, v, _)| assert_eq!(v.causality, causality, "{}", v.name))
            .map(|(_, v, i)| v.element_name(i))
            .collect()
    }

    #[test]
    fn the_coupled_names_are_the_tables_inputs_and_outputs() {
        let measured = crate::ssp::MEASURED;
        let controller = Controller::interface();
        let plant = Plant::interface();
        assert_eq!(names(controller, &measured, Causality::Input), MEASUREMENTS);
        assert_eq!(names(plant, &measured, Causality::Output), MEASUREMENTS);
        assert_eq!(names(controller, &["u"], Causality::Output), CURRENTS);
        assert_eq!(names(plant, &["u"], Causality::Input), CURRENTS);
    }
}

#[cfg(test)]
mod interface_doc {
    use super::{controller::Controller, plant::Plant};
    use crate::fmi2::description::interface_table;
    use crate::fmi2::model::ModelInfo;

    fn check(info: &ModelInfo) {
        let readme =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/interface.md"))
                .expect("docs/interface.md");
        let open = format!("<!-- interface:{} -->\n", info.identifier);
        let start = readme
            .find(&open)
            .expect("interface marker in docs/interface.md")
            + open.len();
        let end = start
            + readme[start..]
                .find("<!-- /interface -->")
                .expect("end marker");
        assert!(
            readme[start..end] == interface_table(info),
            "docs/interface.md's interface table of {} is out of date: paste the output of \
             `cargo run --release --bin package-fmus -- --interface-tables`",
            info.identifier
        );
    }

    #[test]
    fn controller_interface_table_is_current() {
        check(Controller::interface());
    }

    #[test]
    fn plant_interface_table_is_current() {
        check(Plant::interface());
    }
}
