//! Every individual with its traits and parents as CSV, for pandas or R.

use super::Database;
use crate::error::{AnalysisError, Result};
use crate::table::csv_field;
use lineage::Value;
use std::io::Write;
use std::path::Path;

/// Writes every individual of the database to `out`; returns the number of rows written.
pub async fn export_csv(db: &Database, out: &Path) -> Result<usize> {
    let table = db.snapshot().await?.export().await?;
    let write_error = |source| AnalysisError::Write {
        path: out.to_path_buf(),
        source,
    };
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(write_error)?;
    }
    let file = std::fs::File::create(out).map_err(write_error)?;
    let mut w = std::io::BufWriter::new(file);
    writeln!(w, "{}", table.header.join(",")).map_err(write_error)?;
    for row in &table.rows {
        let fields: Vec<String> = row.iter().map(field).collect();
        writeln!(w, "{}", fields.join(",")).map_err(write_error)?;
    }
    w.flush().map_err(write_error)?;
    Ok(table.rows.len())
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
