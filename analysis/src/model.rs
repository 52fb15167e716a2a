//! A robot written as models other simulators load (MJCF for MuJoCo, URDF) with its gait, all or nothing.

use crate::db::StoredOutcome;
use crate::error::{AnalysisError, Result};
use crate::render::source::{RobotSource, Simulated, simulated};
use sim::export::{Gait, ModelOptions, mjcf, urdf};
use std::path::{Path, PathBuf};

/// The commit this program was built from (`unknown` outside a git checkout).
pub const COMMIT: &str = lineage::COMMIT;

/// The three files of one exported robot, as text.
#[derive(Debug, Clone)]
pub struct ModelFiles {
    /// The file stem they are written under.
    pub name: String,
    /// The MuJoCo model (`NAME.xml`).
    pub mjcf: String,
    /// The URDF model (`NAME.urdf`).
    pub urdf: String,
    /// The joint targets at every control tick (`NAME.gait.csv`).
    pub gait: String,
}

/// The models and gait of the robot of `source`, with the settings it is (or was) simulated with: a
/// stored individual's experiment's, a genome's config's, the defaults and the reference gait for a body
/// file. A stored individual not yet evaluated, or whose evaluation failed, is refused: its model would
/// describe a robot the database holds no measurement of.
pub async fn model_files(source: &RobotSource, name: Option<&str>) -> Result<ModelFiles> {
    let (what, phenotype, settings) = match simulated(source).await? {
        Simulated::File {
            title,
            phenotype,
            settings,
        } => (title, phenotype, settings),
        Simulated::Stored(g) => {
            let refuse = |reason: String| AnalysisError::BadIndividual { id: g.id, reason };
            match &g.outcome {
                StoredOutcome::Pending => {
                    return Err(refuse(
                        "it has not been evaluated yet; export it once it has".into(),
                    ));
                }
                StoredOutcome::Failed(why) => {
                    return Err(refuse(format!(
                        "its evaluation failed ({why}), so there is no robot to export"
                    )));
                }
                StoredOutcome::Evaluated(_) => {}
            }
            let RobotSource::Stored { db, .. } = source else {
                return Err(refuse("a stored individual comes from a database".into()));
            };
            let what = format!(
                "individual {} (generation {}) of {}{}",
                g.id,
                g.generation,
                db.display(),
                g.environment_label()
            );
            (what, g.phenotype()?, g.sim.clone())
        }
    };
    let name = name.map_or_else(|| default_name(source), str::to_string);
    let provenance = format!(
        "Written by heredity {} (commit {COMMIT}, engine {}) from {what}",
        env!("CARGO_PKG_VERSION"),
        sim::ENGINE
    );
    let options = ModelOptions {
        name: name.clone(),
        provenance: provenance.clone(),
        settings: settings.clone(),
        physics: sim::Physics::default(),
    };
    let gait = Gait::of(&phenotype, &settings).map_err(|e| AnalysisError::BadInput {
        path: source_path(source).to_path_buf(),
        reason: format!("its brain cannot drive its body: {e}"),
    })?;
    Ok(ModelFiles {
        mjcf: mjcf(&phenotype.body, &options),
        urdf: urdf(&phenotype.body, &options),
        gait: gait.to_csv(&provenance),
        name,
    })
}

fn source_path(source: &RobotSource) -> &Path {
    match source {
        RobotSource::Body(p) => p,
        RobotSource::Genome { genome, .. } => genome,
        RobotSource::Stored { db, .. } => db,
    }
}

/// `individual-N` for a stored robot, the file stem otherwise.
fn default_name(source: &RobotSource) -> String {
    match source {
        RobotSource::Stored { id, .. } => format!("individual-{id}"),
        other => source_path(other)
            .file_stem()
            .map_or_else(|| "robot".into(), |s| s.to_string_lossy().into_owned()),
    }
}

impl ModelFiles {
    /// The paths the files go to in `dir`: `NAME.xml`, `NAME.urdf`, `NAME.gait.csv`.
    pub fn paths(&self, dir: &Path) -> [PathBuf; 3] {
        ["xml", "urdf", "gait.csv"].map(|ext| dir.join(format!("{}.{ext}", self.name)))
    }

    /// Writes the three files into `dir` (which must exist), each first to a hidden temporary file that is
    /// then renamed, so that a failure leaves none of them half-written and none of the new ones behind.
    pub fn write(&self, dir: &Path) -> Result<[PathBuf; 3]> {
        if !dir.is_dir() {
            return Err(AnalysisError::Argument(format!(
                "{} is not a folder; give --out an existing folder",
                dir.display()
            )));
        }
        let paths = self.paths(dir);
        let temps = paths.clone().map(|p| {
            let file = p
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            p.with_file_name(format!(".{file}.partial"))
        });
        let texts = [&self.mjcf, &self.urdf, &self.gait];
        let cleanup = |temps: &[PathBuf]| temps.iter().for_each(|t| drop(std::fs::remove_file(t)));
        for (temp, text) in temps.iter().zip(texts) {
            if let Err(source) = std::fs::write(temp, text) {
                cleanup(&temps);
                return Err(AnalysisError::Write {
                    path: temp.clone(),
                    source,
                });
            }
        }
        // Renaming onto a folder is the one way a rename within one folder fails where the writes worked.
        if let Some(path) = paths.iter().find(|p| p.is_dir()) {
            cleanup(&temps);
            return Err(AnalysisError::Write {
                path: path.clone(),
                source: std::io::Error::new(
                    std::io::ErrorKind::IsADirectory,
                    "a folder has that name",
                ),
            });
        }
        for (k, (temp, path)) in temps.iter().zip(&paths).enumerate() {
            if let Err(source) = std::fs::rename(temp, path) {
                cleanup(&temps);
                cleanup(&paths[..k]);
                return Err(AnalysisError::Write {
                    path: path.clone(),
                    source,
                });
            }
        }
        Ok(paths)
    }
}
