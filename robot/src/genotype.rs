//! A genotype of any encoding, and what every encoding offers: decoding into a phenotype with the
//! settings of an experiment.

use crate::brain::Phenotype;
use crate::encoding::EncodingKind;
use crate::hybrid::{HybridError, HybridGenome};
use crate::lsystem::{LSystemError, LSystemGenome};
use crate::tree::{TreeError, TreeGenome};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The largest `max_modules` an experiment or a request may ask for: twenty times the paper's 50, far beyond
/// any experiment, but small enough that no request can make a worker lay out or simulate an absurd body.
pub const MAX_DECODE_MODULES: usize = 1000;

/// The largest neighbour distance accepted: beyond it every pair of joints of a 50-module body is coupled
/// anyway.
pub const MAX_NEIGHBOUR_DISTANCE: u32 = 100;
/// The largest weight scale accepted (rad/s); far above it the CPG cannot be integrated at any control rate.
pub const MAX_WEIGHT_SCALE: f64 = 100.0;

/// Which pairs of joints a CPG couples, with `neighbour_distance` = d (CPPN brains).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NeighbourRule {
    /// 3-D Manhattan distance at most d (the later Revolve code's rule, 1 or 2 for d = 2).
    #[default]
    Manhattan,
    /// At most d cells between them along a Manhattan path: 3-D Manhattan distance at most d + 1 (the
    /// paper's words, "separated by no more than two empty cells", read literally).
    EmptyCells,
    /// |dx| + |dy| exactly d, z ignored (the Gazebo code the paper ran: distance-1 pairs are not coupled).
    RevolvePlanar,
}

impl NeighbourRule {
    /// Whether joints in cells `a` and `b` are coupled under this rule with distance `d`.
    pub fn coupled(self, a: crate::grid::Cell, b: crate::grid::Cell, d: u32) -> bool {
        let planar = (a.x - b.x).unsigned_abs() + (a.y - b.y).unsigned_abs();
        let full = planar + (a.z - b.z).unsigned_abs();
        match self {
            NeighbourRule::Manhattan => full <= d,
            NeighbourRule::EmptyCells => full <= d.saturating_add(1),
            NeighbourRule::RevolvePlanar => planar == d,
        }
    }

    fn is_default(&self) -> bool {
        *self == NeighbourRule::default()
    }
}

/// How the CPPN's output s (a tanh, in (-1, 1)) becomes a CPG weight (CPPN brains).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WeightMapping {
    /// w = weight_scale * s, symmetric about 0.
    #[default]
    Scaled,
    /// w = 2 s - 1, in (-3, 1): the original code's range mapping with bounds [-1, 1]; `weight_scale`
    /// is not used.
    RevolveAffine,
}

impl WeightMapping {
    /// The CPG weight for CPPN output `s`.
    pub fn weight(self, s: f64, scale: f64) -> f64 {
        match self {
            WeightMapping::Scaled => scale * s,
            WeightMapping::RevolveAffine => 2.0 * s - 1.0,
        }
    }

    fn is_default(&self) -> bool {
        *self == WeightMapping::default()
    }
}

fn is_false(b: &bool) -> bool {
    !*b
}

/// How a genotype becomes a phenotype. The tree encoding uses `max_modules` and `allow_joint_on_joint`;
/// the hybrid encoding uses every setting; the L-system encoding every one but `allow_joint_on_joint`
/// (its development never puts a joint on a joint).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DecodeSettings {
    /// Most modules a body may have.
    pub max_modules: usize,
    /// CPG couplings join joints at most this far apart, as `neighbour_rule` measures (CPPN brains).
    pub neighbour_distance: u32,
    /// Maps the CPPN's output in [-1, 1] to a CPG weight in rad/s (CPPN brains, `Scaled` mapping).
    pub weight_scale: f64,
    /// Whether a tree body may have a joint on a joint (the original tree code allowed it; the paper
    /// forbids it in both encodings). Off: such a genome is rejected.
    #[serde(skip_serializing_if = "is_false")]
    pub allow_joint_on_joint: bool,
    /// Which joints a CPG couples.
    #[serde(skip_serializing_if = "NeighbourRule::is_default")]
    pub neighbour_rule: NeighbourRule,
    /// How a CPPN output becomes a CPG weight.
    #[serde(skip_serializing_if = "WeightMapping::is_default")]
    pub weight_mapping: WeightMapping,
}

impl Default for DecodeSettings {
    fn default() -> Self {
        DecodeSettings {
            max_modules: crate::body::MAX_MODULES,
            neighbour_distance: 2,
            weight_scale: 3.0,
            allow_joint_on_joint: false,
            neighbour_rule: NeighbourRule::Manhattan,
            weight_mapping: WeightMapping::Scaled,
        }
    }
}

/// A decode setting out of its range.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("decode.{name} = {value} is out of range: {expected}")]
pub struct DecodeSettingsError {
    /// The setting.
    pub name: &'static str,
    /// Its value, as text.
    pub value: String,
    /// The accepted range.
    pub expected: &'static str,
}

impl DecodeSettings {
    /// The same settings with another module limit.
    pub fn with_max_modules(self, max_modules: usize) -> DecodeSettings {
        DecodeSettings {
            max_modules,
            ..self
        }
    }

    /// Checks every setting: at least one module, a neighbour distance in [1, 100], a finite weight
    /// scale in (0, 100].
    pub fn validate(&self) -> Result<(), DecodeSettingsError> {
        if self.max_modules < 1 {
            return Err(DecodeSettingsError {
                name: "max_modules",
                value: self.max_modules.to_string(),
                expected: "at least 1",
            });
        }
        if !(1..=MAX_NEIGHBOUR_DISTANCE).contains(&self.neighbour_distance) {
            return Err(DecodeSettingsError {
                name: "neighbour_distance",
                value: self.neighbour_distance.to_string(),
                expected: "1 <= neighbour_distance <= 100",
            });
        }
        // `contains` is false for NaN.
        if !(self.weight_scale > 0.0 && self.weight_scale <= MAX_WEIGHT_SCALE) {
            return Err(DecodeSettingsError {
                name: "weight_scale",
                value: self.weight_scale.to_string(),
                expected: "0 < weight_scale <= 100",
            });
        }
        Ok(())
    }
}

/// Why a genotype does not decode.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DecodeError {
    /// A tree genome that is not valid.
    #[error(transparent)]
    Tree(#[from] TreeError),
    /// An L-system genome that is not valid.
    #[error(transparent)]
    LSystem(#[from] LSystemError),
    /// A hybrid genome that is not valid.
    #[error(transparent)]
    Hybrid(#[from] HybridError),
    /// Settings out of range.
    #[error(transparent)]
    Settings(#[from] DecodeSettingsError),
    /// A genome file that is not JSON at all, so no encoding can be told.
    #[error("not JSON: {0}")]
    Json(String),
}

/// A genotype of one of heredity's encodings.
#[derive(Debug, Clone, PartialEq)]
pub enum Genotype {
    /// The direct tree encoding.
    Tree(TreeGenome),
    /// The indirect encoding: L-system body grammar and CPPN brain.
    LSystem(LSystemGenome),
    /// The tree body with the CPPN brain.
    Hybrid(HybridGenome),
}

/// Grid cells within 3-D Manhattan distance `d` of a cell, itself included: the most joints one joint can be
/// coupled to under the neighbour rule (the octahedral numbers).
fn cells_within(d: u64) -> u64 {
    (2 * d + 1) * (2 * d * d + 2 * d + 3) / 3
}

impl Genotype {
    /// An upper bound on the work of decoding this genotype with `settings`, in CPPN evaluations of one node
    /// or link: for a CPPN brain, every joint (at most `max_modules`) queries the CPPN once for itself and
    /// once per coupled joint (at most the cells within the neighbour distance, and at most `max_modules`),
    /// each query touching every node and link; a body without a CPPN costs one unit per module. Servers
    /// bound it before decoding (`worker/src/limits.rs`).
    pub fn decode_work(&self, settings: &DecodeSettings) -> u64 {
        let modules = settings.max_modules as u64;
        let cppn = match self {
            Genotype::Tree(_) => return modules,
            Genotype::LSystem(g) => &g.cppn,
            Genotype::Hybrid(g) => &g.cppn,
        };
        // Inputs and the output count as nodes too.
        let size = (cppn.hidden().len() + cppn.links().len() + 9) as u64;
        let couplings = cells_within(u64::from(settings.neighbour_distance)).min(modules);
        modules.saturating_mul(couplings + 1).saturating_mul(size)
    }

    /// The robot this genotype grows into, with the experiment's decode settings (checked first).
    pub fn decode(&self, settings: &DecodeSettings) -> Result<Phenotype, DecodeError> {
        settings.validate()?;
        match self {
            Genotype::Tree(g) => Ok(g.decode_with(settings)?),
            Genotype::LSystem(g) => Ok(g.decode(settings)?),
            Genotype::Hybrid(g) => Ok(g.decode(settings)?),
        }
    }

    /// The genotype as JSON, for people and other tools (the tree encoding writes its module tree with
    /// genes, the L-system encoding its grammar and CPPN, the hybrid encoding its body and CPPN).
    pub fn to_json(&self) -> String {
        match self {
            Genotype::Tree(g) => g.to_json(),
            Genotype::LSystem(g) => g.to_json(),
            Genotype::Hybrid(g) => g.to_json(),
        }
    }

    /// A genotype from the JSON [`Genotype::to_json`] writes; the encoding is told by the keys (a hybrid
    /// genome has `body`, an L-system genome `grammar` or `cppn`, a tree genome is a module tree with
    /// `module` at its root).
    pub fn from_json(text: &str) -> Result<Genotype, DecodeError> {
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| DecodeError::Json(e.to_string()))?;
        if value.get("body").is_some() {
            Ok(Genotype::Hybrid(HybridGenome::from_value(&value)?))
        } else if value.get("grammar").is_some() || value.get("cppn").is_some() {
            Ok(Genotype::LSystem(LSystemGenome::from_value(&value)?))
        } else {
            Ok(Genotype::Tree(TreeGenome::from_value(&value)?))
        }
    }

    /// The encoding this genotype belongs to.
    pub fn encoding(&self) -> EncodingKind {
        match self {
            Genotype::Tree(_) => EncodingKind::Tree,
            Genotype::LSystem(_) => EncodingKind::LSystem,
            Genotype::Hybrid(_) => EncodingKind::Hybrid,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn neighbourhoods_are_octahedral_numbers() {
        assert_eq!(
            [0, 1, 2, 3].map(cells_within),
            [1, 7, 25, 63],
            "a cell, then 6 faces, then 25 within two steps"
        );
    }

    #[test]
    fn a_file_that_is_not_json_is_no_encodings_error() {
        let e = Genotype::from_json("{\"grammar\": ").unwrap_err();
        assert!(matches!(e, DecodeError::Json(_)), "{e:?}");
        assert!(e.to_string().starts_with("not JSON: "), "{e}");
    }

    #[test]
    fn settings_out_of_range_are_named() {
        assert!(DecodeSettings::default().validate().is_ok());
        let bad = [
            DecodeSettings {
                max_modules: 0,
                ..Default::default()
            },
            DecodeSettings {
                neighbour_distance: 0,
                ..Default::default()
            },
            DecodeSettings {
                weight_scale: f64::NAN,
                ..Default::default()
            },
            DecodeSettings {
                weight_scale: 0.0,
                ..Default::default()
            },
        ];
        let names: Vec<&str> = bad.iter().map(|s| s.validate().unwrap_err().name).collect();
        assert_eq!(
            names,
            [
                "max_modules",
                "neighbour_distance",
                "weight_scale",
                "weight_scale"
            ]
        );
        let msg = bad[1].validate().unwrap_err().to_string();
        assert_eq!(
            msg,
            "decode.neighbour_distance = 0 is out of range: 1 <= neighbour_distance <= 100"
        );
    }
}
