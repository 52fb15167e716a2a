//! The ancestry picture: an individual's ancestors back some generations as a family tree, one row per
//! generation (the oldest at the top, the individual at the bottom), every ancestor drawn once however many
//! paths lead to it (inbreeding makes the ancestry a DAG, not a tree), an edge from each parent to its
//! child, and each node the robot's picture with its id, generation and speed.

mod draw;
mod layout;

pub use draw::{png, svg, write};
pub use layout::{Layout, layout};

use crate::dataset::Status;
use crate::db::{Database, stored_genotypes_each};
use crate::error::{AnalysisError, Result};
use crate::traits::Trait;
use robot::Body;
use std::collections::BTreeMap;

/// The deepest ancestry drawn: 2^8 = 256 possible ancestors in the oldest row, beyond which a picture per
/// ancestor stops being readable.
pub const MAX_DEPTH: u32 = 8;

/// One individual of the ancestry.
#[derive(Debug, Clone)]
pub struct Node {
    /// Row id.
    pub id: i64,
    /// Generation.
    pub generation: u32,
    /// Parents' row ids (none in generation 0).
    pub parents: Vec<i64>,
    /// Evaluation status.
    pub status: Status,
    /// Stored fitness.
    pub fitness: Option<f64>,
    /// Stored speed (cm/s).
    pub speed: Option<f64>,
    /// Its body, or why it cannot be drawn.
    pub body: std::result::Result<Body, String>,
}

/// An individual with its ancestors to a depth.
#[derive(Debug, Clone)]
pub struct FamilyTree {
    /// The individual whose ancestry it is.
    pub root: i64,
    /// Generations asked for.
    pub depth: u32,
    /// Every individual in it, each once, by id.
    pub nodes: BTreeMap<i64, Node>,
    /// (parent, child) for every child in it whose parents are in it, sorted.
    pub edges: Vec<(i64, i64)>,
    /// The database it was read from (for the title).
    pub source: String,
}

/// Checks a depth asked for: at least 1, at most [`MAX_DEPTH`].
pub fn check_depth(depth: u32) -> Result<()> {
    if depth == 0 {
        return Err(AnalysisError::Argument(
            "the depth must be at least 1 generation: depth 0 is the individual alone (`analysis render` \
             draws it)"
                .into(),
        ));
    }
    if depth > MAX_DEPTH {
        return Err(AnalysisError::Argument(format!(
            "the depth must be at most {MAX_DEPTH} generations (asked for {depth}): a deeper ancestry has \
             too many ancestors to draw each as a picture; `analysis lineage` prints any depth"
        )));
    }
    Ok(())
}

/// The ancestry of `id` back `depth` generations, with every member's body decoded from its stored genotype
/// (one read of the database for the ancestry, one for the genotypes).
pub async fn load(db: &Database, id: i64, depth: u32) -> Result<FamilyTree> {
    check_depth(depth)?;
    let ancestors = db
        .snapshot()
        .await?
        .ancestry(id, depth, Trait::SPEED.column())
        .await?;
    let ids: Vec<i64> = ancestors.iter().map(|a| a.id).collect();
    let mut genotypes = stored_genotypes_each(db, &ids).await?;
    let mut nodes = BTreeMap::new();
    for a in ancestors {
        let body = match genotypes.remove(&a.id) {
            Some(Ok(g)) => g.body().map_err(|e| reason(&e)),
            Some(Err(e)) => Err(reason(&e)),
            None => Err("its genotype is missing".to_string()),
        };
        nodes.insert(
            a.id,
            Node {
                id: a.id,
                generation: a.generation,
                parents: a.parents,
                status: a.status,
                fitness: a.fitness,
                speed: a.value,
                body,
            },
        );
    }
    Ok(FamilyTree::new(
        id,
        depth,
        nodes,
        db.path().display().to_string(),
    ))
}

/// Why an individual cannot be drawn, without the "individual N" its node already says.
fn reason(e: &AnalysisError) -> String {
    match e {
        AnalysisError::BadIndividual { reason, .. } => reason.clone(),
        other => other.to_string(),
    }
}

impl FamilyTree {
    /// A tree of the given nodes; edges join every node to those of its parents that are among them.
    pub fn new(root: i64, depth: u32, nodes: BTreeMap<i64, Node>, source: String) -> FamilyTree {
        let mut edges: Vec<(i64, i64)> = nodes
            .values()
            .flat_map(|n| n.parents.iter().map(move |&p| (p, n.id)))
            .filter(|(p, _)| nodes.contains_key(p))
            .collect();
        edges.sort_unstable();
        edges.dedup();
        FamilyTree {
            root,
            depth,
            nodes,
            edges,
            source,
        }
    }

    /// The generations present, oldest first.
    pub fn generations(&self) -> Vec<u32> {
        let mut g: Vec<u32> = self.nodes.values().map(|n| n.generation).collect();
        g.sort_unstable();
        g.dedup();
        g
    }

    /// Whether member `id` has parents that are not drawn (they are beyond the depth).
    pub fn has_hidden_parents(&self, id: i64) -> bool {
        self.nodes
            .get(&id)
            .is_some_and(|n| n.parents.iter().any(|p| !self.nodes.contains_key(p)))
    }

    /// A one-line description of the tree, for its title.
    pub fn title(&self) -> String {
        let root = self.nodes.get(&self.root);
        let g = root.map_or(String::new(), |n| format!(" (generation {})", n.generation));
        let back = format!(
            "{} generation{} back",
            self.depth,
            if self.depth == 1 { "" } else { "s" }
        );
        match self.nodes.len().saturating_sub(1) {
            0 => format!(
                "Ancestry of #{}{g}, {back}: no ancestors (it has no parents)",
                self.root
            ),
            1 => format!("Ancestry of #{}{g}, {back}: 1 ancestor", self.root),
            n => format!(
                "Ancestry of #{}{g}, {back}: {n} ancestors, each drawn once",
                self.root
            ),
        }
    }
}
