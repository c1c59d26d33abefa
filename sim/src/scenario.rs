//! Scenario files: the world a trial runs in (terrain, friction, start, goal, seed).
//!
//! A scenario is a TOML file (format in `scenarios/README.md`). The six paper scenarios ship
//! with the crate ([`Scenario::builtin`], compiled in, so the binary works from any directory);
//! users write their own and load them with [`Scenario::load`]. Unknown keys are refused and
//! every value is validated after parsing, with the offending field named in the error.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::terrain::TerrainSpec;

/// The shipped scenarios: `(name, TOML text)`.
const BUILTIN: [(&str, &str); 6] = [
    ("flat", include_str!("../../scenarios/flat.toml")),
    ("stairs-1", include_str!("../../scenarios/stairs-1.toml")),
    ("stairs-2", include_str!("../../scenarios/stairs-2.toml")),
    ("stones", include_str!("../../scenarios/stones.toml")),
    ("gap", include_str!("../../scenarios/gap.toml")),
    ("uneven", include_str!("../../scenarios/uneven.toml")),
];

/// Why a scenario could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The TOML did not parse or a field is missing, unknown or of the wrong type.
    #[error("scenario {origin}: {message}")]
    Parse {
        /// File path or builtin name.
        origin: String,
        /// What the TOML parser said (it names the field and the line).
        message: String,
    },
    /// A value is out of range.
    #[error("scenario {origin}: `{field}` {reason}")]
    Invalid {
        /// File path or builtin name.
        origin: String,
        /// The dotted field name, e.g. `terrain.steps`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// No shipped scenario has this name.
    #[error("no builtin scenario {name:?}; the builtins are {known}")]
    UnknownBuiltin {
        /// The name asked for.
        name: String,
        /// The names that exist, comma-separated.
        known: String,
    },
}

/// A value out of range, before the origin is attached.
#[derive(Debug)]
pub(crate) struct InvalidField {
    pub(crate) field: String,
    pub(crate) reason: String,
}

impl InvalidField {
    pub(crate) fn new(field: &str, reason: impl Into<String>) -> Self {
        InvalidField {
            field: field.to_owned(),
            reason: reason.into(),
        }
    }
}

/// Checks `value` is finite and within `[min, max]`.
pub(crate) fn check_range(field: &str, value: f64, min: f64, max: f64) -> Result<(), InvalidField> {
    if !value.is_finite() {
        return Err(InvalidField::new(
            field,
            format!("must be finite, got {value}"),
        ));
    }
    if value < min || value > max {
        return Err(InvalidField::new(
            field,
            format!("must be in [{min}, {max}], got {value}"),
        ));
    }
    Ok(())
}

/// Checks `value` is finite and strictly positive, at most `max`.
pub(crate) fn check_positive(field: &str, value: f64, max: f64) -> Result<(), InvalidField> {
    if !value.is_finite() || value <= 0.0 || value > max {
        return Err(InvalidField::new(
            field,
            format!("must be > 0 and <= {max}, got {value}"),
        ));
    }
    Ok(())
}

/// Where and how the robot starts.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartPose {
    /// Trunk x in the world, m.
    pub x_m: f64,
    /// Trunk y in the world, m.
    pub y_m: f64,
    /// Heading about +z, rad. Default 0 (facing +x).
    #[serde(default)]
    pub yaw_rad: f64,
    /// Trunk pitch about its y axis, rad (negative = nose up), e.g. to start on a ramp with the
    /// trunk parallel to it. Default 0.
    #[serde(default)]
    pub pitch_rad: f64,
    /// Height of the lowest foot above the terrain at spawn, m. Default 0.005.
    #[serde(default = "default_clearance_m")]
    pub foot_clearance_m: f64,
}

fn default_clearance_m() -> f64 {
    0.005
}

/// Where the robot should go.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoalSpec {
    /// Goal x in the world, m.
    pub x_m: f64,
    /// Goal y in the world, m.
    pub y_m: f64,
    /// The goal counts as reached when the trunk is horizontally this close, m. Default 0.15.
    #[serde(default = "default_tolerance_m")]
    pub tolerance_m: f64,
}

fn default_tolerance_m() -> f64 {
    0.15
}

/// Coulomb friction of the terrain (and the feet): one coefficient, no static/kinetic split.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionSpec {
    /// Friction coefficient, e.g. 0.1, 0.2, 0.4, 0.8; in [0, 2].
    pub mu: f64,
}

/// A world for one trial. Build one with [`Scenario::load`], [`Scenario::builtin`] or
/// [`Scenario::from_toml_str`]; the fields are public so a caller can vary friction or seed.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name (e.g. `stairs-2`).
    pub name: String,
    /// One line saying what the scenario is. Default empty.
    #[serde(default)]
    pub description: String,
    /// Seed of everything random in the trial: generated terrain and sensor noise.
    pub seed: u64,
    /// Trial time limit, s.
    pub time_limit_s: f64,
    /// Ground friction.
    pub friction: FrictionSpec,
    /// Start pose.
    pub start: StartPose,
    /// Goal.
    pub goal: GoalSpec,
    /// Terrain shape.
    pub terrain: TerrainSpec,
}

impl Scenario {
    /// Parses and validates a scenario from TOML text; `origin` names it in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Scenario, ScenarioError> {
        let scenario: Scenario = toml::from_str(text).map_err(|err| ScenarioError::Parse {
            origin: origin.to_owned(),
            message: err.to_string(),
        })?;
        scenario
            .validate()
            .map_err(|invalid| ScenarioError::Invalid {
                origin: origin.to_owned(),
                field: invalid.field,
                reason: invalid.reason,
            })?;
        Ok(scenario)
    }

    /// Reads, parses and validates a scenario file.
    pub fn load(path: impl AsRef<Path>) -> Result<Scenario, ScenarioError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Read {
            path: path.to_owned(),
            source,
        })?;
        Scenario::from_toml_str(&text, &path.display().to_string())
    }

    /// A shipped scenario by name: `flat`, `stairs-1`, `stairs-2`, `stones`, `gap`, `uneven`.
    pub fn builtin(name: &str) -> Result<Scenario, ScenarioError> {
        let (_, text) = BUILTIN.iter().find(|(n, _)| *n == name).ok_or_else(|| {
            ScenarioError::UnknownBuiltin {
                name: name.to_owned(),
                known: Scenario::builtin_names().join(", "),
            }
        })?;
        Scenario::from_toml_str(text, &format!("builtin {name}"))
    }

    /// The names of the shipped scenarios.
    pub fn builtin_names() -> Vec<&'static str> {
        BUILTIN.iter().map(|(n, _)| *n).collect()
    }

    /// A builtin name, or else a path to a file.
    pub fn builtin_or_load(name_or_path: &str) -> Result<Scenario, ScenarioError> {
        if BUILTIN.iter().any(|(n, _)| *n == name_or_path) {
            Scenario::builtin(name_or_path)
        } else {
            Scenario::load(name_or_path)
        }
    }

    /// The same scenario with another friction coefficient (validated).
    pub fn with_friction(mut self, mu: f64) -> Result<Scenario, ScenarioError> {
        self.friction.mu = mu;
        self.validate().map_err(|invalid| ScenarioError::Invalid {
            origin: self.name.clone(),
            field: invalid.field,
            reason: invalid.reason,
        })?;
        Ok(self)
    }

    pub(crate) fn validate(&self) -> Result<(), InvalidField> {
        if self.name.trim().is_empty() {
            return Err(InvalidField::new("name", "must not be empty"));
        }
        check_positive("time_limit_s", self.time_limit_s, 1.0e5)?;
        check_range("friction.mu", self.friction.mu, 0.0, 2.0)?;
        check_range("start.x_m", self.start.x_m, -1.0e3, 1.0e3)?;
        check_range("start.y_m", self.start.y_m, -1.0e3, 1.0e3)?;
        check_range("start.yaw_rad", self.start.yaw_rad, -10.0, 10.0)?;
        check_range("start.pitch_rad", self.start.pitch_rad, -1.0, 1.0)?;
        check_range(
            "start.foot_clearance_m",
            self.start.foot_clearance_m,
            0.0,
            0.5,
        )?;
        check_range("goal.x_m", self.goal.x_m, -1.0e3, 1.0e3)?;
        check_range("goal.y_m", self.goal.y_m, -1.0e3, 1.0e3)?;
        check_positive("goal.tolerance_m", self.goal.tolerance_m, 100.0)?;
        self.terrain.validate()
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn every_builtin_scenario_parses_and_validates() {
        for name in Scenario::builtin_names() {
            let scenario = Scenario::builtin(name).unwrap();
            assert_eq!(scenario.name, name);
        }
    }

    #[test]
    fn unknown_builtin_lists_the_known_names() {
        let err = Scenario::builtin("moon").unwrap_err().to_string();
        assert!(err.contains("stairs-2"), "{err}");
    }
}
