//! The robot traits stored per individual, by the names of their database columns.

use crate::error::AnalysisError;
use std::fmt;
use std::str::FromStr;

/// A trait column of the `individuals` table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Trait {
    /// The fitness the run selected on (the speed, in the paper's setup).
    Fitness,
    /// Straight-line speed of the core over the evaluation, cm/s.
    Speed,
    /// 1 - mean |roll| + |pitch| of the core over 360 degrees.
    Balance,
    /// Number of modules, the core included.
    Size,
    /// Number of joints.
    Joints,
    /// Number of bricks.
    Bricks,
    /// Bounding-box extent along x, in cells.
    ExtentX,
    /// Bounding-box extent along y, in cells.
    ExtentY,
    /// Bounding-box extent along z, in cells.
    ExtentZ,
    /// Shorter over longer side of the x-y bounding box.
    Proportion,
    /// Filled share of the 3-D bounding box.
    Coverage,
    /// Leaves over the most limbs a body of this size can have.
    Limbs,
    /// Best mirror symmetry about the core's x-z or y-z plane.
    Symmetry,
    /// Modules with every slot filled over the most a body of this size can have.
    Branching,
}

impl Trait {
    /// Every trait, in column order.
    pub const ALL: [Trait; 14] = [
        Trait::Fitness,
        Trait::Speed,
        Trait::Balance,
        Trait::Size,
        Trait::Joints,
        Trait::Bricks,
        Trait::ExtentX,
        Trait::ExtentY,
        Trait::ExtentZ,
        Trait::Proportion,
        Trait::Coverage,
        Trait::Limbs,
        Trait::Symmetry,
        Trait::Branching,
    ];

    /// Number of traits.
    pub const COUNT: usize = Trait::ALL.len();

    /// The six traits of the paper, which span the overall trait space by default.
    pub const PAPER: [Trait; 6] = [
        Trait::Proportion,
        Trait::Size,
        Trait::Limbs,
        Trait::Coverage,
        Trait::Speed,
        Trait::Balance,
    ];

    /// The column name, which is also the name users type.
    pub fn name(self) -> &'static str {
        match self {
            Trait::Fitness => "fitness",
            Trait::Speed => "speed",
            Trait::Balance => "balance",
            Trait::Size => "size",
            Trait::Joints => "joints",
            Trait::Bricks => "bricks",
            Trait::ExtentX => "extent_x",
            Trait::ExtentY => "extent_y",
            Trait::ExtentZ => "extent_z",
            Trait::Proportion => "proportion",
            Trait::Coverage => "coverage",
            Trait::Limbs => "limbs",
            Trait::Symmetry => "symmetry",
            Trait::Branching => "branching",
        }
    }

    /// Axis label: the name with its unit where it has one.
    pub fn label(self) -> String {
        match self.unit() {
            Some(u) => format!("{} ({u})", self.name()),
            None => self.name().to_string(),
        }
    }

    /// The unit of the trait, if it has one.
    pub fn unit(self) -> Option<&'static str> {
        match self {
            Trait::Fitness | Trait::Speed => Some("cm/s"),
            Trait::Size | Trait::Joints | Trait::Bricks => Some("modules"),
            Trait::ExtentX | Trait::ExtentY | Trait::ExtentZ => Some("cells"),
            _ => None,
        }
    }

    /// Position in [`Trait::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Every trait name, comma separated, for error messages and help.
    pub fn known_names() -> String {
        Trait::ALL.map(Trait::name).join(", ")
    }
}

impl fmt::Display for Trait {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Trait {
    type Err = AnalysisError;

    fn from_str(s: &str) -> Result<Trait, AnalysisError> {
        let wanted = s.trim().to_ascii_lowercase().replace('-', "_");
        Trait::ALL
            .into_iter()
            .find(|t| t.name() == wanted)
            .ok_or_else(|| AnalysisError::UnknownTrait {
                name: s.to_string(),
                known: Trait::known_names(),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_index_matches_order() {
        for (i, t) in Trait::ALL.into_iter().enumerate() {
            assert_eq!(t.index(), i);
            assert_eq!(t.name().parse::<Trait>().unwrap(), t);
        }
        assert_eq!("Extent-X".parse::<Trait>().unwrap(), Trait::ExtentX);
    }

    #[test]
    fn an_unknown_trait_lists_the_known_ones() {
        let e = "wingspan".parse::<Trait>().unwrap_err().to_string();
        assert!(e.contains("wingspan"), "{e}");
        assert!(e.contains("proportion") && e.contains("branching"), "{e}");
    }
}
