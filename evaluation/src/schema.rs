//! The trait schema: one descriptor per trait of an evaluation, in database column order.
//!
//! Everything that lists traits (the database columns and their bindings, analysis' trait list and help, the
//! e2e comparisons) iterates over [`TRAITS`], so a new trait is one descriptor here plus one migration.

use crate::Traits;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::str::FromStr;

/// Whether a trait is measured on the body or on its motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TraitKind {
    /// Computed from the body alone, before any simulation.
    Morphological,
    /// Measured from the simulated motion.
    Behavioural,
}

/// How a trait's values are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Storage {
    /// A count, stored as an SQLite INTEGER.
    Integer,
    /// A real number, stored as an SQLite REAL.
    Real,
}

/// What the schema knows about one trait.
#[derive(Debug)]
pub struct TraitDescriptor {
    /// The name: the database column and what users type.
    pub name: &'static str,
    /// The unit, if it has one.
    pub unit: Option<&'static str>,
    /// Body or motion.
    pub kind: TraitKind,
    /// Integer or real.
    pub storage: Storage,
    /// One line saying what it measures.
    pub about: &'static str,
    read: fn(&Traits) -> f64,
}

impl TraitDescriptor {
    /// The trait's value in an evaluation's traits.
    pub fn read(&self, traits: &Traits) -> f64 {
        (self.read)(traits)
    }

    /// Its position in [`TRAITS`].
    pub fn index(&self) -> usize {
        TRAITS
            .iter()
            .position(|t| std::ptr::eq(t, self))
            .unwrap_or_else(|| unreachable!("every descriptor lives in TRAITS"))
    }
}

// Names are unique (a test checks), so a name identifies a trait.
impl PartialEq for TraitDescriptor {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
    }
}

impl Eq for TraitDescriptor {}

/// Every trait, in database column order.
pub static TRAITS: [TraitDescriptor; 13] = [
    TraitDescriptor {
        name: "speed",
        unit: Some("cm/s"),
        kind: TraitKind::Behavioural,
        storage: Storage::Real,
        about: "Straight-line speed of the core over the evaluation, cm/s.",
        read: |t| t.speed,
    },
    TraitDescriptor {
        name: "balance",
        unit: None,
        kind: TraitKind::Behavioural,
        storage: Storage::Real,
        about: "1 - mean |roll| + |pitch| of the core over 360 degrees.",
        read: |t| t.balance,
    },
    TraitDescriptor {
        name: "size",
        unit: Some("modules"),
        kind: TraitKind::Morphological,
        storage: Storage::Integer,
        about: "Number of modules, the core included.",
        read: |t| t.morphology.size.into(),
    },
    TraitDescriptor {
        name: "joints",
        unit: Some("modules"),
        kind: TraitKind::Morphological,
        storage: Storage::Integer,
        about: "Number of joints.",
        read: |t| t.morphology.joints.into(),
    },
    TraitDescriptor {
        name: "bricks",
        unit: Some("modules"),
        kind: TraitKind::Morphological,
        storage: Storage::Integer,
        about: "Number of bricks.",
        read: |t| t.morphology.bricks.into(),
    },
    TraitDescriptor {
        name: "extent_x",
        unit: Some("cells"),
        kind: TraitKind::Morphological,
        storage: Storage::Integer,
        about: "Bounding-box extent along x, in cells.",
        read: |t| t.morphology.extent[0].into(),
    },
    TraitDescriptor {
        name: "extent_y",
        unit: Some("cells"),
        kind: TraitKind::Morphological,
        storage: Storage::Integer,
        about: "Bounding-box extent along y, in cells.",
        read: |t| t.morphology.extent[1].into(),
    },
    TraitDescriptor {
        name: "extent_z",
        unit: Some("cells"),
        kind: TraitKind::Morphological,
        storage: Storage::Integer,
        about: "Bounding-box extent along z, in cells.",
        read: |t| t.morphology.extent[2].into(),
    },
    TraitDescriptor {
        name: "proportion",
        unit: None,
        kind: TraitKind::Morphological,
        storage: Storage::Real,
        about: "Shorter over longer side of the x-y bounding box.",
        read: |t| t.morphology.proportion,
    },
    TraitDescriptor {
        name: "coverage",
        unit: None,
        kind: TraitKind::Morphological,
        storage: Storage::Real,
        about: "Filled share of the 3-D bounding box.",
        read: |t| t.morphology.coverage,
    },
    TraitDescriptor {
        name: "limbs",
        unit: None,
        kind: TraitKind::Morphological,
        storage: Storage::Real,
        about: "Leaves over the most limbs a body of this size can have.",
        read: |t| t.morphology.limbs,
    },
    TraitDescriptor {
        name: "symmetry",
        unit: None,
        kind: TraitKind::Morphological,
        storage: Storage::Real,
        about: "Best mirror symmetry about the core's x-z or y-z plane.",
        read: |t| t.morphology.symmetry,
    },
    TraitDescriptor {
        name: "branching",
        unit: None,
        kind: TraitKind::Morphological,
        storage: Storage::Real,
        about: "Modules with every slot filled over the most a body of this size can have.",
        read: |t| t.morphology.branching,
    },
];

/// Every trait name, comma separated, for help and error messages.
pub fn trait_names() -> String {
    TRAITS.iter().map(|t| t.name).collect::<Vec<_>>().join(", ")
}

/// The trait an experiment selects on: a trait of the schema, by name in configs and databases.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct FitnessTrait(&'static TraitDescriptor);

impl FitnessTrait {
    /// The paper's fitness, and the only one before fitness became a setting.
    pub fn speed() -> FitnessTrait {
        FitnessTrait(&TRAITS[0])
    }

    /// Its descriptor.
    pub fn descriptor(self) -> &'static TraitDescriptor {
        self.0
    }

    /// The fitness of an evaluation.
    pub fn of(self, traits: &Traits) -> f64 {
        self.0.read(traits)
    }
}

impl Default for FitnessTrait {
    fn default() -> Self {
        FitnessTrait::speed()
    }
}

impl fmt::Debug for FitnessTrait {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "FitnessTrait({})", self.0.name)
    }
}

impl fmt::Display for FitnessTrait {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.0.name)
    }
}

/// A fitness name that is not a trait.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown trait {0:?}; the traits are: {known}", known = trait_names())]
pub struct UnknownTrait(pub String);

impl FromStr for FitnessTrait {
    type Err = UnknownTrait;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        TRAITS
            .iter()
            .find(|t| t.name == s)
            .map(FitnessTrait)
            .ok_or_else(|| UnknownTrait(s.to_string()))
    }
}

impl Serialize for FitnessTrait {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.0.name)
    }
}

impl<'de> Deserialize<'de> for FitnessTrait {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        name.parse().map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_columns_and_speed_is_the_default_fitness() {
        let mut names: Vec<_> = TRAITS.iter().map(|t| t.name).collect();
        assert!(
            names
                .iter()
                .all(|n| n.chars().all(|c| c.is_ascii_lowercase() || c == '_'))
        );
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), TRAITS.len());
        assert_eq!(FitnessTrait::default().descriptor().name, "speed");
        for (i, t) in TRAITS.iter().enumerate() {
            assert_eq!(t.index(), i);
        }
    }

    #[test]
    fn fitness_reads_its_trait_and_rejects_unknown_names() {
        let f: FitnessTrait = "balance".parse().unwrap();
        let e = "wingspan".parse::<FitnessTrait>().unwrap_err().to_string();
        assert!(e.contains("wingspan") && e.contains("branching"), "{e}");
        let json = serde_json::to_string(&f).unwrap();
        assert_eq!(json, "\"balance\"");
        assert_eq!(serde_json::from_str::<FitnessTrait>(&json).unwrap(), f);
    }
}
