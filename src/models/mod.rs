//! The models behind the FMUs, each a [`Model`](crate::fmi2::model::Model) on the shared
//! FMI layer: a variable table plus `exit_initialization` and `do_step`.

pub mod controller;
pub mod null;
pub mod plant;
pub mod robot_package;
pub mod robot_plant;

#[cfg(test)]
mod tests {
    use super::{controller::Controller, null::NullController, plant::Plant};
    use crate::fmi2::description::model_description;
    use crate::fmi2::model::Model;
    use crate::fmi2::variables::check_table;

    fn checks<M: Model>() {
        check_table(M::VARIABLES, M::ENUMERATIONS).unwrap();
        // The checked-in model description is the generated one: regenerate it with
        // `scripts/build-fmus --write-descriptions` after changing a variable table.
        let path = format!(
            "{}/modelDescription/{}.xml",
            env!("CARGO_MANIFEST_DIR"),
            M::MODEL_IDENTIFIER
        );
        let checked_in = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            checked_in == model_description::<M>(),
            "{path} has drifted from the variable table of {}: run \
             scripts/build-fmus --write-descriptions and review the diff",
            M::MODEL_IDENTIFIER
        );
    }

    #[test]
    fn controller_table_and_description() {
        checks::<Controller>();
    }

    #[test]
    fn plant_table_and_description() {
        checks::<Plant>();
    }

    #[test]
    fn null_table_and_description() {
        checks::<NullController>();
    }

    #[test]
    fn every_guid_differs() {
        let g = [
            crate::fmi2::guid::<Controller>(),
            crate::fmi2::guid::<Plant>(),
            crate::fmi2::guid::<NullController>(),
        ];
        assert!(g[0] != g[1] && g[1] != g[2] && g[0] != g[2]);
    }
}

#[cfg(test)]
mod readme {
    use super::{controller::Controller, plant::Plant};
    use crate::fmi2::description::interface_table;
    use crate::fmi2::model::Model;

    fn check<M: Model>() {
        let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md"))
            .expect("README.md");
        let open = format!("<!-- interface:{} -->\n", M::MODEL_IDENTIFIER);
        let start = readme.find(&open).expect("interface marker in README.md") + open.len();
        let end = start
            + readme[start..]
                .find("<!-- /interface -->")
                .expect("end marker");
        assert!(
            readme[start..end] == interface_table::<M>(),
            "README.md's interface table of {} is out of date: paste the output of \
             `cargo run --release --bin package-fmus -- --interface-tables`",
            M::MODEL_IDENTIFIER
        );
    }

    #[test]
    fn controller_interface_table_is_current() {
        check::<Controller>();
    }

    #[test]
    fn plant_interface_table_is_current() {
        check::<Plant>();
    }
}
