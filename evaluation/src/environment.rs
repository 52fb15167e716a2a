//! The ground a robot is evaluated on: flat (the default), a tilted plane, rough ground or steps, and the
//! friction of its surface.
//!
//! Read from a config's `[sim.environment]` table:
//!
//! ```toml
//! [sim.environment]
//! kind = "slope"      # flat | slope | rough | steps
//! angle = 10.0        # slope: degrees, 0..=45
//! direction = 0.0     # slope: the uphill direction, degrees from +x
//! friction = 1.0      # the ground's friction coefficient, 0 < friction <= 1
//! ```
//!
//! `rough` takes `amplitude` (m, the highest bump above the mean, 0..=0.5), `wavelength` (m, 0.05..=10) and
//! `seed`; `steps` takes `height` (m, 0 < height <= 0.2) and `depth` (m, 0.05..=10). A key another kind
//! takes is an error that names it.

use crate::settings::{SettingsError, check};
use serde::{Deserialize, Serialize};

/// The friction coefficient of the ground (and of every module) unless a config says otherwise.
pub const GROUND_FRICTION: f64 = 1.0;

/// The shape of the ground.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub enum Ground {
    /// The plane z = 0.
    #[default]
    Flat,
    /// A plane tilted by `angle` degrees, rising towards `direction` (degrees from +x, counter-clockwise).
    Slope {
        /// Tilt (degrees).
        angle: f64,
        /// The uphill direction (degrees).
        direction: f64,
    },
    /// A smooth random heightfield of bumps `wavelength` apart, at most `amplitude` above or below z = 0.
    Rough {
        /// Largest height above (and depth below) the mean (m).
        amplitude: f64,
        /// Distance between bumps (m).
        wavelength: f64,
        /// The random stream of the field: the same seed gives the same ground.
        seed: u64,
    },
    /// Square terraces around the start, each `height` above the one inside it and `depth` deep; the
    /// robot starts on the central one, `depth` wide.
    Steps {
        /// Rise of each step (m).
        height: f64,
        /// Tread of each step (m).
        depth: f64,
    },
}

/// Where a robot is evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "EnvironmentTable", into = "EnvironmentTable")]
pub struct Environment {
    /// The ground's shape.
    pub ground: Ground,
    /// Its friction coefficient (the contact's, as the robot's modules have 1).
    pub friction: f64,
}

impl Default for Environment {
    fn default() -> Self {
        Environment {
            ground: Ground::Flat,
            friction: GROUND_FRICTION,
        }
    }
}

impl Environment {
    /// Flat ground at the default friction: what every evaluation had before environments existed.
    pub fn is_default(&self) -> bool {
        *self == Environment::default()
    }

    /// Checks every parameter against its sane range; the error names it as the config does.
    pub fn validate(&self) -> Result<(), SettingsError> {
        check(
            "environment.friction",
            self.friction,
            self.friction > 0.0 && self.friction <= 1.0,
            "0 < friction <= 1",
        )?;
        match self.ground {
            Ground::Flat => Ok(()),
            Ground::Slope { angle, direction } => {
                check(
                    "environment.angle",
                    angle,
                    (0.0..=45.0).contains(&angle),
                    "0 <= angle <= 45 degrees",
                )?;
                check(
                    "environment.direction",
                    direction,
                    direction.abs() <= 360.0,
                    "-360 <= direction <= 360 degrees",
                )
            }
            Ground::Rough {
                amplitude,
                wavelength,
                ..
            } => {
                check(
                    "environment.amplitude",
                    amplitude,
                    (0.0..=0.5).contains(&amplitude),
                    "0 <= amplitude <= 0.5 m",
                )?;
                check(
                    "environment.wavelength",
                    wavelength,
                    (0.05..=10.0).contains(&wavelength),
                    "0.05 m <= wavelength <= 10 m",
                )
            }
            Ground::Steps { height, depth } => {
                check(
                    "environment.height",
                    height,
                    height > 0.0 && height <= 0.2,
                    "0 < height <= 0.2 m",
                )?;
                check(
                    "environment.depth",
                    depth,
                    (0.05..=10.0).contains(&depth),
                    "0.05 m <= depth <= 10 m",
                )
            }
        }
    }
}

/// The kinds of ground, as a config names them.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum Kind {
    #[default]
    Flat,
    Slope,
    Rough,
    Steps,
}

/// `[sim.environment]` as written: the kind and whichever parameters it takes.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(crate) struct EnvironmentTable {
    /// An entry's name in a list of environments; refused in a single `[sim.environment]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) name: Option<String>,
    kind: Kind,
    #[serde(skip_serializing_if = "Option::is_none")]
    angle: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    direction: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    amplitude: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    wavelength: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    seed: Option<u64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    height: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    depth: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    friction: Option<f64>,
}

impl TryFrom<EnvironmentTable> for Environment {
    type Error = String;

    fn try_from(t: EnvironmentTable) -> Result<Self, String> {
        if t.name.is_some() {
            return Err(
                "environment.name names an entry of `environments = [...]`, not [sim.environment]"
                    .into(),
            );
        }
        let kind = match t.kind {
            Kind::Flat => "flat",
            Kind::Slope => "slope",
            Kind::Rough => "rough",
            Kind::Steps => "steps",
        };
        let takes: &[&str] = match t.kind {
            Kind::Flat => &[],
            Kind::Slope => &["angle", "direction"],
            Kind::Rough => &["amplitude", "wavelength", "seed"],
            Kind::Steps => &["height", "depth"],
        };
        let given = [
            ("angle", t.angle.is_some()),
            ("direction", t.direction.is_some()),
            ("amplitude", t.amplitude.is_some()),
            ("wavelength", t.wavelength.is_some()),
            ("seed", t.seed.is_some()),
            ("height", t.height.is_some()),
            ("depth", t.depth.is_some()),
        ];
        if let Some((key, _)) = given.iter().find(|(k, set)| *set && !takes.contains(k)) {
            return Err(format!(
                "environment.{key} is not a parameter of {kind} ground (it takes: {})",
                if takes.is_empty() {
                    "none".to_string()
                } else {
                    takes.join(", ")
                }
            ));
        }
        let required = |key: &str, v: Option<f64>| {
            v.ok_or_else(|| format!("environment.{key} is required for {kind} ground"))
        };
        let ground = match t.kind {
            Kind::Flat => Ground::Flat,
            Kind::Slope => Ground::Slope {
                angle: required("angle", t.angle)?,
                direction: t.direction.unwrap_or(0.0),
            },
            Kind::Rough => Ground::Rough {
                amplitude: required("amplitude", t.amplitude)?,
                wavelength: required("wavelength", t.wavelength)?,
                seed: t.seed.unwrap_or(0),
            },
            Kind::Steps => Ground::Steps {
                height: required("height", t.height)?,
                depth: required("depth", t.depth)?,
            },
        };
        Ok(Environment {
            ground,
            friction: t.friction.unwrap_or(GROUND_FRICTION),
        })
    }
}

impl From<Environment> for EnvironmentTable {
    fn from(e: Environment) -> Self {
        let mut t = EnvironmentTable {
            friction: (e.friction != GROUND_FRICTION).then_some(e.friction),
            ..EnvironmentTable::default()
        };
        match e.ground {
            Ground::Flat => {}
            Ground::Slope { angle, direction } => {
                t.kind = Kind::Slope;
                (t.angle, t.direction) = (Some(angle), Some(direction));
            }
            Ground::Rough {
                amplitude,
                wavelength,
                seed,
            } => {
                t.kind = Kind::Rough;
                (t.amplitude, t.wavelength, t.seed) =
                    (Some(amplitude), Some(wavelength), Some(seed));
            }
            Ground::Steps { height, depth } => {
                t.kind = Kind::Steps;
                (t.height, t.depth) = (Some(height), Some(depth));
            }
        }
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Environment, String> {
        serde_json::from_str::<Environment>(text).map_err(|e| e.to_string())
    }

    #[test]
    fn each_kind_reads_its_parameters_and_round_trips() {
        let slope = parse(r#"{"kind": "slope", "angle": 10.0, "direction": 90.0}"#).unwrap();
        assert_eq!(
            slope.ground,
            Ground::Slope {
                angle: 10.0,
                direction: 90.0
            }
        );
        assert_eq!(slope.friction, GROUND_FRICTION);
        let rough =
            parse(r#"{"kind": "rough", "amplitude": 0.02, "wavelength": 0.5, "seed": 3, "friction": 0.7}"#)
                .unwrap();
        assert_eq!(rough.friction, 0.7);
        let steps = parse(r#"{"kind": "steps", "height": 0.03, "depth": 0.4}"#).unwrap();
        for e in [Environment::default(), slope, rough, steps] {
            let text = serde_json::to_string(&e).unwrap();
            assert_eq!(parse(&text).unwrap(), e, "{text}");
            assert!(e.validate().is_ok(), "{e:?}");
        }
        assert_eq!(
            serde_json::to_string(&Environment::default()).unwrap(),
            r#"{"kind":"flat"}"#
        );
    }

    #[test]
    fn bad_environments_are_errors_that_name_the_key() {
        let e = parse(r#"{"kind": "ice"}"#).unwrap_err();
        assert!(e.contains("unknown variant `ice`"), "{e}");
        let e = parse(r#"{"kind": "slope", "amplitude": 0.1, "angle": 5.0}"#).unwrap_err();
        assert!(
            e.contains("environment.amplitude is not a parameter of slope ground"),
            "{e}"
        );
        let e = parse(r#"{"kind": "rough", "amplitude": 0.1}"#).unwrap_err();
        assert!(e.contains("environment.wavelength is required"), "{e}");
        let steep = parse(r#"{"kind": "slope", "angle": 60.0}"#).unwrap();
        assert_eq!(steep.validate().unwrap_err().name, "environment.angle");
        let negative = parse(r#"{"kind": "rough", "amplitude": -0.1, "wavelength": 1.0}"#).unwrap();
        assert_eq!(
            negative.validate().unwrap_err().name,
            "environment.amplitude"
        );
        let slippery = parse(r#"{"kind": "flat", "friction": 0.0}"#).unwrap();
        assert_eq!(
            slippery.validate().unwrap_err().name,
            "environment.friction"
        );
    }
}
