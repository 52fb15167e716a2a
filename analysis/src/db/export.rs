//! Every individual with its traits and parents as CSV, for pandas or R; and every individual's result in
//! each environment of a list, in a table of its own.

use super::Database;
use crate::error::{AnalysisError, Result};
use crate::table::csv_field;
use lineage::Value;
use std::io::Write;
use std::path::Path;

/// Which stored table an export writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Export {
    /// One row per individual: its traits (in a list of environments, the mean over them) and parents.
    Individuals,
    /// One row per individual and environment of its experiment's list: the traits measured there.
    Environments,
}

/// Writes every individual of the database to `out`; returns the number of rows written.
pub async fn export_csv(db: &Database, out: &Path) -> Result<usize> {
    export_all(std::slice::from_ref(db), out, Export::Individuals).await
}

/// Writes the `which` table of every database of `dbs` to `out` as one table, gzip-compressed when the name
/// ends in `.gz` (pandas and R read either in one line). With several databases a first column `database`
/// names each row's file (its stem, e.g. `tree` for a study arm), since ids are only unique within a
/// database. The table goes to a temporary file beside `out`, renamed over it at the end, so that a failure
/// leaves no half-written table. Returns the number of rows written.
pub async fn export_all(dbs: &[Database], out: &Path, which: Export) -> Result<usize> {
    let write_error = |source| AnalysisError::Write {
        path: out.to_path_buf(),
        source,
    };
    let mut tables = Vec::with_capacity(dbs.len());
    for db in dbs {
        let stem = db
            .path()
            .file_stem()
            .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
        let mut snapshot = db.snapshot().await?;
        let table = match which {
            Export::Individuals => snapshot.export().await?,
            Export::Environments => snapshot.export_environments().await?,
        };
        tables.push((stem, table));
    }
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(write_error)?;
    }
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let temp = out.with_file_name(format!(".{name}.partial"));
    let written = write_tables(&tables, &temp, name.ends_with(".gz")).and_then(|n| {
        std::fs::rename(&temp, out)?;
        Ok(n)
    });
    written.map_err(|source| {
        let _ = std::fs::remove_file(&temp);
        write_error(source)
    })
}

fn write_tables(
    tables: &[(String, lineage::ExportTable)],
    path: &Path,
    gzip: bool,
) -> std::io::Result<usize> {
    let file = std::io::BufWriter::new(std::fs::File::create(path)?);
    let mut w: Box<dyn Write> = if gzip {
        Box::new(flate2::write::GzEncoder::new(
            file,
            flate2::Compression::best(),
        ))
    } else {
        Box::new(file)
    };
    let several = tables.len() > 1;
    let mut rows = 0;
    for (k, (stem, table)) in tables.iter().enumerate() {
        if k == 0 {
            let lead = if several { "database," } else { "" };
            writeln!(w, "{lead}{}", table.header.join(","))?;
        }
        let lead = if several {
            format!("{},", csv_field(stem))
        } else {
            String::new()
        };
        for row in &table.rows {
            let fields: Vec<String> = row.iter().map(field).collect();
            writeln!(w, "{lead}{}", fields.join(","))?;
        }
        rows += table.rows.len();
    }
    w.flush()?;
    drop(w);
    Ok(rows)
}

/// One value as CSV text: empty for NULL, shortest round-trip form for reals.
fn field(v: &Value) -> String {
    match v {
        Value::Null => String::new(),
        Value::Int(v) => v.to_string(),
        Value::Seed(v) => v.to_string(),
        Value::Real(v) => crate::format::exact(*v),
        Value::Text(s) => csv_field(s),
    }
}
