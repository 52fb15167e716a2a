//! The Prometheus text exposition format, version 0.0.4: `# HELP` and `# TYPE` lines, then the samples of
//! each family (https://prometheus.io/docs/instrumenting/exposition_formats/).

use crate::{Histogram, LabelledCounter};
use std::fmt::Write;

/// A page of metric families being written.
#[derive(Debug, Default)]
pub struct Exposition {
    out: String,
}

impl Exposition {
    /// An empty page.
    pub fn new() -> Exposition {
        Exposition::default()
    }

    /// A counter; `name` ends in `_total`, as Prometheus' naming rules ask.
    pub fn counter(&mut self, name: &str, help: &str, value: u64) {
        self.header(name, help, "counter");
        self.sample(name, &[], &value.to_string());
    }

    /// A gauge.
    pub fn gauge(&mut self, name: &str, help: &str, value: f64) {
        self.header(name, help, "gauge");
        self.sample(name, &[], &number(value));
    }

    /// A counter with one sample per value of its label.
    pub fn labelled_counter<const N: usize>(
        &mut self,
        name: &str,
        help: &str,
        counter: &LabelledCounter<N>,
    ) {
        self.header(name, help, "counter");
        for (value, count) in counter.snapshot() {
            self.sample(name, &[(counter.label(), value)], &count.to_string());
        }
    }

    /// A histogram: cumulative `_bucket` samples with their `le` bound, `+Inf` last, then `_sum` and
    /// `_count`.
    pub fn histogram<const N: usize>(&mut self, name: &str, help: &str, h: &Histogram<N>) {
        let s = h.snapshot();
        self.header(name, help, "histogram");
        let bucket = format!("{name}_bucket");
        let mut cumulative = 0;
        for (bound, n) in h.bounds().iter().zip(s.buckets) {
            cumulative += n;
            self.sample(&bucket, &[("le", &number(*bound))], &cumulative.to_string());
        }
        self.sample(&bucket, &[("le", "+Inf")], &s.count.to_string());
        self.sample(&format!("{name}_sum"), &[], &number(s.sum));
        self.sample(&format!("{name}_count"), &[], &s.count.to_string());
    }

    /// The page.
    pub fn finish(self) -> String {
        self.out
    }

    fn header(&mut self, name: &str, help: &str, kind: &str) {
        // Writing to a String cannot fail.
        let _ = writeln!(self.out, "# HELP {name} {}", escape_help(help));
        let _ = writeln!(self.out, "# TYPE {name} {kind}");
    }

    fn sample(&mut self, name: &str, labels: &[(&str, &str)], value: &str) {
        self.out.push_str(name);
        if !labels.is_empty() {
            self.out.push('{');
            for (i, (k, v)) in labels.iter().enumerate() {
                if i > 0 {
                    self.out.push(',');
                }
                let _ = write!(self.out, "{k}=\"{}\"", escape_label(v));
            }
            self.out.push('}');
        }
        self.out.push(' ');
        self.out.push_str(value);
        self.out.push('\n');
    }
}

/// A sample value as Prometheus parses it: `+Inf`, `-Inf`, `NaN`, or a decimal number.
fn number(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else if v == f64::INFINITY {
        "+Inf".into()
    } else if v == f64::NEG_INFINITY {
        "-Inf".into()
    } else {
        // Rust's shortest round-trip formatting: "0.005", "1", "12.5".
        format!("{v}")
    }
}

/// HELP text: backslash and line feed escaped.
fn escape_help(s: &str) -> String {
    s.replace('\\', "\\\\").replace('\n', "\\n")
}

/// A label value: backslash, double quote and line feed escaped.
fn escape_label(s: &str) -> String {
    s.replace('\\', "\\\\")
        .replace('"', "\\\"")
        .replace('\n', "\\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn families_are_written_in_the_text_format() {
        let failed = LabelledCounter::new("cause", ["simulation", "gave_up"]);
        failed.inc("gave_up");
        let h = Histogram::new([0.5, 1.0]);
        h.observe(0.25);
        h.observe(0.75);
        h.observe(3.0);
        let mut e = Exposition::new();
        e.counter("x_done_total", "Done.\nReally \\ done.", 3);
        e.gauge("x_alive", "Alive.", 2.0);
        e.labelled_counter("x_failed_total", "Failed.", &failed);
        e.histogram("x_seconds", "Seconds.", &h);
        assert_eq!(
            e.finish(),
            "# HELP x_done_total Done.\\nReally \\\\ done.\n\
             # TYPE x_done_total counter\n\
             x_done_total 3\n\
             # HELP x_alive Alive.\n\
             # TYPE x_alive gauge\n\
             x_alive 2\n\
             # HELP x_failed_total Failed.\n\
             # TYPE x_failed_total counter\n\
             x_failed_total{cause=\"simulation\"} 0\n\
             x_failed_total{cause=\"gave_up\"} 1\n\
             # HELP x_seconds Seconds.\n\
             # TYPE x_seconds histogram\n\
             x_seconds_bucket{le=\"0.5\"} 1\n\
             x_seconds_bucket{le=\"1\"} 2\n\
             x_seconds_bucket{le=\"+Inf\"} 3\n\
             x_seconds_sum 4\n\
             x_seconds_count 3\n"
        );
    }

    #[test]
    fn values_and_labels_are_escaped_and_special_floats_spelled_as_prometheus_reads_them() {
        assert_eq!(number(f64::NAN), "NaN");
        assert_eq!(number(f64::INFINITY), "+Inf");
        assert_eq!(number(f64::NEG_INFINITY), "-Inf");
        assert_eq!(number(0.005), "0.005");
        assert_eq!(number(-2.5), "-2.5");
        assert_eq!(escape_label("a\"b\\c\nd"), "a\\\"b\\\\c\\nd");
    }
}
