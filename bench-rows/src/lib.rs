//! What a bench prints for the docs: the Markdown table a doc section holds, under the one line that names
//! the commit, date and machine it was measured on, so that a re-run replaces the section's rows instead of
//! adding paragraphs.
//!
//! `HEREDITY_COMMIT` and `HEREDITY_MACHINE` override what the line says (the machine's name is free text:
//! "the 2-core development machine, beside a niced study").

use std::process::Command;

/// A Markdown table: a header, its rule (which sets each column's alignment) and rows.
pub struct Table {
    lines: Vec<String>,
}

impl Table {
    /// `header` and `rule` as Markdown writes them: `| body | modules |` and `|---|---:|`.
    pub fn new(header: &str, rule: &str) -> Table {
        Table {
            lines: vec![header.to_string(), rule.to_string()],
        }
    }

    /// Adds a row of cells; an empty cell is an empty column.
    pub fn row<S: AsRef<str>>(&mut self, cells: &[S]) -> &mut Table {
        let cells: Vec<String> = cells
            .iter()
            .map(|c| match c.as_ref() {
                "" => " ".to_string(),
                c => format!(" {c} "),
            })
            .collect();
        self.lines.push(format!("|{}|", cells.join("|")));
        self
    }
}

/// Prints, at the end of a bench's output, the provenance line and `tables` as the doc section `section`
/// (`docs/performance-simulation.md, "Throughput"`) holds them.
pub fn print(section: &str, tables: &[&Table]) {
    println!("\nRows for {section}:\n\n{}", provenance());
    for table in tables {
        println!("\n{}", table.lines.join("\n"));
    }
}

/// `Measured at commit `abc1234`, 2026-12-24, host `x` (its CPU, 2 CPUs).`
pub fn provenance() -> String {
    format!(
        "Measured at commit {}, {}, {}.",
        commit(),
        today(),
        machine()
    )
}

/// `x` rounded to `digits` significant digits, in plain notation: 0.0042, 12.1, 289.
pub fn significant(x: f64, digits: i32) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let decimals = (digits - 1 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.decimals$}")
}

/// `n` with a comma between thousands: 100,000.
pub fn thousands(n: u64) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (k, c) in digits.chars().enumerate() {
        if k > 0 && (digits.len() - k).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

fn commit() -> String {
    if let Ok(c) = std::env::var("HEREDITY_COMMIT") {
        return format!("`{c}`");
    }
    let git = |args: &[&str]| {
        let out = Command::new("git").args(args).output().ok()?;
        out.status
            .success()
            .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
    };
    match git(&["rev-parse", "--short", "HEAD"]) {
        // Figures from a tree with edits are not that commit's; say so rather than cite it bare.
        Some(hash) => match git(&["status", "--porcelain", "--untracked-files=no"]) {
            Some(changes) if changes.is_empty() => format!("`{hash}`"),
            _ => format!("`{hash}` with uncommitted changes"),
        },
        None => "unknown (no git; set HEREDITY_COMMIT)".to_string(),
    }
}

fn machine() -> String {
    if let Ok(m) = std::env::var("HEREDITY_MACHINE") {
        return m;
    }
    let read = |p: &str| std::fs::read_to_string(p).unwrap_or_default();
    let host = read("/proc/sys/kernel/hostname").trim().to_string();
    let cpuinfo = read("/proc/cpuinfo");
    let model = cpuinfo
        .lines()
        .find_map(|l| l.strip_prefix("model name")?.split_once(':'))
        .map_or("unknown CPU", |(_, m)| m.trim());
    let cpus = std::thread::available_parallelism().map_or(0, usize::from);
    format!("host `{host}` ({model}, {cpus} CPUs)")
}

/// Today's date (UTC) as `YYYY-MM-DD`.
fn today() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (y, m, d) = civil_from_days((secs / 86_400) as i64);
    format!("{y:04}-{m:02}-{d:02}")
}

/// The proleptic Gregorian date `days` after 1970-01-01 (Howard Hinnant's `civil_from_days`).
fn civil_from_days(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (era * 400 + yoe + i64::from(m <= 2), m, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(20_819), (2027, 1, 1));
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
    }

    #[test]
    fn numbers() {
        assert_eq!(significant(0.00421, 2), "0.0042");
        assert_eq!(significant(12.14, 3), "12.1");
        assert_eq!(significant(289.4, 3), "289");
        assert_eq!(significant(1449.0, 3), "1449");
        assert_eq!(thousands(100_000), "100,000");
        assert_eq!(thousands(480), "480");
        assert_eq!(thousands(1_234_567), "1,234,567");
    }

    #[test]
    fn empty_cells_stay_columns() {
        let mut t = Table::new("| call | gRPC | in-process |", "|---|---:|---:|");
        t.row(&["Info", "146 µs", ""]);
        assert_eq!(t.lines[2], "| Info | 146 µs | |");
    }
}
