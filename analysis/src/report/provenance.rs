//! Where every run of a report comes from: the code that created it, the engine that evaluated it and
//! the config it was run with (written beside the report, one file per distinct config).

use crate::dataset::Dataset;
use crate::table::{Cell, Table};

/// A config file to write beside the report.
pub struct ConfigFile {
    /// Path relative to the report directory.
    pub path: String,
    /// The config as the run stored it.
    pub text: String,
}

/// The provenance table (one row per run) and the distinct configs it names.
pub fn provenance(dataset: &Dataset) -> (Table, Vec<ConfigFile>) {
    let mut table = Table::new(
        "engines",
        "Code, engine and config of every run",
        &["database", "experiment", "run", "code", "engine", "config"],
    );
    let mut configs: Vec<ConfigFile> = Vec::new();
    for r in &dataset.runs {
        let config = if r.config.is_empty() {
            "unknown".to_string()
        } else {
            config_path(&mut configs, &r.source, &r.name, &r.config)
        };
        table.push(vec![
            Cell::text(r.source.display().to_string()),
            Cell::text(&r.name),
            Cell::int(r.run),
            Cell::text(if r.code_version.is_empty() {
                "unknown"
            } else {
                &r.code_version
            }),
            Cell::text(r.engine.as_deref().unwrap_or("unknown")),
            Cell::text(config),
        ]);
    }
    (table, configs)
}

/// The file of this config, added to `configs` the first time it is seen: `configs/<database>-<experiment>.toml`,
/// numbered when one experiment name has several texts.
fn config_path(
    configs: &mut Vec<ConfigFile>,
    source: &std::path::Path,
    name: &str,
    text: &str,
) -> String {
    let db = source
        .file_stem()
        .map_or_else(|| "db".into(), |s| s.to_string_lossy().into_owned());
    let base = format!("configs/{}", super::assemble::stem(&[&db, name]));
    if let Some(c) = configs
        .iter()
        .find(|c| c.text == text && c.path.starts_with(&base))
    {
        return c.path.clone();
    }
    let taken = configs.iter().filter(|c| c.path.starts_with(&base)).count();
    let path = if taken == 0 {
        format!("{base}.toml")
    } else {
        format!("{base}-{}.toml", taken + 1)
    };
    configs.push(ConfigFile {
        path: path.clone(),
        text: text.to_string(),
    });
    path
}
