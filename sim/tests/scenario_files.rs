//! Scenario files: the shipped ones load from disk as they do from the binary; bad ones fail
//! with an error naming the field.
#![allow(clippy::unwrap_used)]

use foothold_sim::{Scenario, ScenarioError};

const STAIRS_2: &str = include_str!("../../scenarios/stairs-2.toml");

fn parse(text: &str) -> Result<Scenario, ScenarioError> {
    Scenario::from_toml_str(text, "test")
}

#[test]
fn shipped_files_on_disk_match_the_builtins() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios");
    for name in Scenario::builtin_names() {
        let from_disk = Scenario::load(format!("{dir}/{name}.toml")).unwrap();
        assert_eq!(from_disk, Scenario::builtin(name).unwrap(), "{name}");
    }
}

#[test]
fn a_missing_field_is_named() {
    let text = STAIRS_2.replace("riser_m = 0.15\n", "");
    let err = parse(&text).unwrap_err().to_string();
    assert!(err.contains("riser_m"), "{err}");
}

#[test]
fn negative_friction_is_refused_naming_friction_mu() {
    let text = STAIRS_2.replace("mu = 0.2", "mu = -0.2");
    let err = parse(&text).unwrap_err().to_string();
    assert!(err.contains("friction.mu"), "{err}");
}

#[test]
fn zero_steps_is_refused_naming_terrain_steps() {
    let text = STAIRS_2.replace("steps = 10", "steps = 0");
    let err = parse(&text).unwrap_err().to_string();
    assert!(err.contains("terrain.steps"), "{err}");
}

#[test]
fn an_unknown_field_is_named() {
    let text = STAIRS_2.replace("riser_m = 0.15", "riser_m = 0.15\nrisr_m = 0.15");
    let err = parse(&text).unwrap_err().to_string();
    assert!(err.contains("risr_m"), "{err}");
}

#[test]
fn an_unknown_terrain_kind_is_named() {
    let text = STAIRS_2.replace("kind = \"stairs\"", "kind = \"escalator\"");
    let err = parse(&text).unwrap_err().to_string();
    assert!(err.contains("escalator"), "{err}");
}

#[test]
fn a_missing_file_names_the_path() {
    let err = Scenario::load("/nonexistent/x.toml")
        .unwrap_err()
        .to_string();
    assert!(err.contains("/nonexistent/x.toml"), "{err}");
}
