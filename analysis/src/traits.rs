//! The values stored per individual that analysis works on: the fitness and every trait of the trait schema
//! ([`sim::TRAITS`]), by the names of their database columns.

use crate::error::AnalysisError;
use sim::{TRAITS, TraitDescriptor};
use std::fmt;
use std::str::FromStr;

/// The fitness column (0) or a trait of the schema (k, for `TRAITS[k - 1]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Trait(u8);

/// The index of the schema trait called `name`; a compile error for a name the schema does not have.
const fn schema_index(name: &str) -> u8 {
    let mut k = 0;
    while k < TRAITS.len() {
        let (a, b) = (TRAITS[k].name.as_bytes(), name.as_bytes());
        if a.len() == b.len() {
            let mut i = 0;
            while i < a.len() && a[i] == b[i] {
                i += 1;
            }
            if i == a.len() {
                return k as u8 + 1;
            }
        }
        k += 1;
    }
    panic!("no such trait in the schema")
}

impl Trait {
    /// Number of values: the fitness and every schema trait.
    pub const COUNT: usize = TRAITS.len() + 1;

    /// The fitness the run selected on (the speed, in the paper's setup).
    pub const FITNESS: Trait = Trait(0);
    /// Straight-line speed of the core.
    pub const SPEED: Trait = Trait(schema_index("speed"));
    /// Number of modules.
    pub const SIZE: Trait = Trait(schema_index("size"));

    /// Every value, in column order: the fitness, then the schema's traits.
    pub const ALL: [Trait; Trait::COUNT] = {
        let mut all = [Trait(0); Trait::COUNT];
        let mut k = 0;
        while k < Trait::COUNT {
            all[k] = Trait(k as u8);
            k += 1;
        }
        all
    };

    /// The six traits of the paper, which span the overall trait space by default.
    pub const PAPER: [Trait; 6] = [
        Trait(schema_index("proportion")),
        Trait::SIZE,
        Trait(schema_index("limbs")),
        Trait(schema_index("coverage")),
        Trait::SPEED,
        Trait(schema_index("balance")),
    ];

    /// The schema's descriptor, for every value but the fitness.
    pub fn descriptor(self) -> Option<&'static TraitDescriptor> {
        (self.0 as usize).checked_sub(1).map(|k| &TRAITS[k])
    }

    /// The stored column it is read from.
    pub fn column(self) -> lineage::Column {
        match self.descriptor() {
            Some(d) => lineage::Column::Trait(d),
            None => lineage::Column::Fitness,
        }
    }

    /// The column name, which is also the name users type.
    pub fn name(self) -> &'static str {
        self.descriptor().map_or("fitness", |d| d.name)
    }

    /// Axis label: the name with its unit where it has one.
    pub fn label(self) -> String {
        match self.unit() {
            Some(u) => format!("{} ({u})", self.name()),
            None => self.name().to_string(),
        }
    }

    /// The unit of the value, if it has one; the fitness's depends on the trait a run selected on
    /// ([`Dataset::fitness_unit`](crate::Dataset::fitness_unit)).
    pub fn unit(self) -> Option<&'static str> {
        self.descriptor().and_then(|d| d.unit)
    }

    /// Position in [`Trait::ALL`].
    pub fn index(self) -> usize {
        self.0 as usize
    }

    /// Every name, comma separated, for error messages and help.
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
    fn names_round_trip_and_follow_the_schema() {
        for (i, t) in Trait::ALL.into_iter().enumerate() {
            assert_eq!(t.index(), i);
            assert_eq!(t.name().parse::<Trait>().unwrap(), t);
        }
        assert_eq!(Trait::ALL[0], Trait::FITNESS);
        for (k, d) in TRAITS.iter().enumerate() {
            assert_eq!(Trait::ALL[k + 1].name(), d.name);
        }
        assert_eq!("Extent-X".parse::<Trait>().unwrap().name(), "extent_x");
        assert_eq!(Trait::SPEED.label(), "speed (cm/s)");
    }

    #[test]
    fn an_unknown_trait_lists_the_known_ones() {
        let e = "wingspan".parse::<Trait>().unwrap_err().to_string();
        assert!(e.contains("wingspan"), "{e}");
        assert!(e.contains("proportion") && e.contains("branching"), "{e}");
    }
}
