//! The models behind the FMUs, each a [`Model`](crate::fmi2::model::Model) on the shared
//! FMI layer: a variable table plus `exit_initialization` and `do_step`.

pub mod controller;
pub mod null;
pub mod plant;
pub mod robot_resources;

#[cfg(test)]
mod tests {
    use super::{controller::Controller, null::NullController, plant::Plant};
    use crate::fmi2::description::model_description;
    use crate::fmi2::model::ModelInfo;
    use crate::fmi2::variables::check_table;

    fn checks(info: ModelInfo) {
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
            checked_in == model_description(&info),
            "{path} has drifted from the variable table of {}: run \
             scripts/build-fmus --write-descriptions and review the diff",
            info.identifier
        );
    }

    #[test]
    fn controller_table_and_description() {
        checks(Controller::INFO);
    }

    #[test]
    fn plant_table_and_description() {
        checks(Plant::INFO);
    }

    #[test]
    fn null_table_and_description() {
        checks(NullController::INFO);
    }

    #[test]
    fn every_guid_differs() {
        let g = [
            crate::fmi2::guid(&Controller::INFO),
            crate::fmi2::guid(&Plant::INFO),
            crate::fmi2::guid(&NullController::INFO),
        ];
        assert!(g[0] != g[1] && g[1] != g[2] && g[0] != g[2]);
    }
}

#[cfg(test)]
mod readme {
    use super::{controller::Controller, plant::Plant};
    use crate::fmi2::description::interface_table;
    use crate::fmi2::model::ModelInfo;

    fn check(info: ModelInfo) {
        let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md"))
            .expect("README.md");
        let open = format!("<!-- interface:{} -->\n", info.identifier);
        let start = readme.find(&open).expect("interface marker in README.md") + open.len();
        let end = start
            + readme[start..]
                .find("<!-- /interface -->")
                .expect("end marker");
        assert!(
            readme[start..end] == interface_table(&info),
            "README.md's interface table of {} is out of date: paste the output of \
             `cargo run --release --bin package-fmus -- --interface-tables`",
            info.identifier
        );
    }

    #[test]
    fn controller_interface_table_is_current() {
        check(Controller::INFO);
    }

    #[test]
    fn plant_interface_table_is_current() {
        check(Plant::INFO);
    }
}
