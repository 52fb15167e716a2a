//! Tree genome files: the body file format, each joint with an
//! `"oscillator": {"period": .., "phase": .., "amplitude": ..}` key.
//!
//! Floats are written with the shortest representation that reads back to the same bits (serde_json's
//! `float_roundtrip` feature makes the reading side exact too), so files round-trip losslessly.

use super::error::TreeError;
use super::genes::check;
use super::{Gene, TreeGenome};
use crate::body::{BodyError, ModuleKind, Node, read_tree, write_tree};
use crate::brain::Oscillator;
use serde_json::{Map, Value};

const GENES: [&str; 3] = ["period", "phase", "amplitude"];

/// A genome as a JSON value. Non-finite genes (which no valid genome has) are written as `null`.
pub fn to_value(genome: &TreeGenome) -> Value {
    write_tree(&genome.root, &mut |node, obj| {
        if let Some(o) = &node.payload {
            let mut genes = Map::new();
            for (name, v) in GENES.into_iter().zip([o.period, o.phase, o.amplitude]) {
                genes.insert(name.into(), Value::from(v));
            }
            obj.insert("oscillator".into(), Value::Object(genes));
        }
    })
}

/// A genome as pretty-printed JSON.
pub fn to_json(genome: &TreeGenome) -> String {
    // A tree of plain values always serialises.
    serde_json::to_string_pretty(&to_value(genome)).unwrap_or_default()
}

/// Reads a genome file; see [`from_value`].
pub fn from_json(text: &str) -> Result<TreeGenome, TreeError> {
    let value: Value = serde_json::from_str(text).map_err(|e| BodyError::Json(e.to_string()))?;
    from_value(&value)
}

/// Reads a genome from parsed JSON. Checks the body file's rules and the genes (every joint has an
/// in-range oscillator, nothing else has one), not placement: collisions and size are found by decoding.
pub fn from_value(value: &Value) -> Result<TreeGenome, TreeError> {
    // Gene problems ride along as payloads, so that the body reader's own errors keep their types.
    let raw: Node<Result<Gene, TreeError>> = read_tree(value, &mut |kind, extra, path| {
        if let Some(k) = extra.keys().find(|k| *k != "oscillator") {
            return Err(BodyError::Json(format!(
                "unknown key {k:?} at {path} (expected module, rotation, children, oscillator)"
            )));
        }
        Ok(read_gene(kind, extra.get("oscillator"), path))
    })?;
    let mut first = None;
    // `map` walks in body order, so the error reported is the first module's in that order.
    let root = raw.map(&mut |n| match &n.payload {
        Ok(gene) => *gene,
        Err(e) => {
            first.get_or_insert_with(|| e.clone());
            None
        }
    });
    match first {
        Some(e) => Err(e),
        None => Ok(TreeGenome { root }),
    }
}

fn read_gene(kind: ModuleKind, value: Option<&Value>, path: &str) -> Result<Gene, TreeError> {
    match (kind, value) {
        (ModuleKind::Joint, Some(v)) => {
            let osc = read_oscillator(v, path)?;
            check(&osc, || path.to_string())?;
            Ok(Some(osc))
        }
        (ModuleKind::Joint, None) => Err(TreeError::MissingOscillator { path: path.into() }),
        (_, None) => Ok(None),
        (kind, Some(_)) => Err(TreeError::UnexpectedOscillator {
            kind,
            path: path.into(),
        }),
    }
}

fn read_oscillator(value: &Value, path: &str) -> Result<Oscillator, TreeError> {
    let malformed = |problem: String| TreeError::MalformedOscillator {
        problem,
        path: path.into(),
    };
    let obj = value
        .as_object()
        .ok_or_else(|| malformed("expected an object with period, phase, amplitude".into()))?;
    if let Some(k) = obj.keys().find(|k| !GENES.contains(&k.as_str())) {
        return Err(malformed(format!(
            "unknown key {k:?} (expected period, phase, amplitude)"
        )));
    }
    let gene = |name: &str| -> Result<f64, TreeError> {
        let v = obj
            .get(name)
            .ok_or_else(|| malformed(format!("no {name:?}")))?;
        v.as_f64()
            .ok_or_else(|| malformed(format!("{name:?} is {v}, not a number")))
    };
    Ok(Oscillator {
        period: gene("period")?,
        phase: gene("phase")?,
        amplitude: gene("amplitude")?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"{"module":"core","children":{"left":{"module":"joint","rotation":90,
        "oscillator":{"period":1.5,"phase":0.25,"amplitude":0.5},
        "children":{"front":{"module":"brick","rotation":270}}}}}"#;

    #[test]
    fn a_genome_file_reads_and_round_trips() {
        let g = from_json(GOOD).unwrap();
        let joint = g.root.child(crate::grid::Slot::Left).unwrap();
        assert_eq!(
            joint.payload,
            Some(Oscillator {
                period: 1.5,
                phase: 0.25,
                amplitude: 0.5
            })
        );
        assert_eq!(from_json(&to_json(&g)).unwrap(), g);
        // A genome file is also a valid body file once the genes are dropped.
        assert_eq!(
            crate::body::from_json(&crate::body::to_json(&g.root)).unwrap(),
            g.root.shape()
        );
    }

    fn err(text: &str) -> TreeError {
        from_json(text).unwrap_err()
    }

    #[test]
    fn bad_genes_name_the_module() {
        let no_genes = r#"{"module":"core","children":{"front":{"module":"joint","rotation":0}}}"#;
        assert_eq!(
            err(no_genes),
            TreeError::MissingOscillator {
                path: "core.front".into()
            }
        );
        let on_brick = r#"{"module":"core","children":{"back":{"module":"brick","rotation":0,
            "oscillator":{"period":1,"phase":0,"amplitude":0}}}}"#;
        assert_eq!(
            err(on_brick),
            TreeError::UnexpectedOscillator {
                kind: ModuleKind::Brick,
                path: "core.back".into()
            }
        );
        let out = GOOD.replace("\"phase\":0.25", "\"phase\":1.25");
        assert!(
            matches!(err(&out), TreeError::BadGene { gene: "phase", path, .. } if path == "core.left")
        );
        let short = GOOD.replace("\"period\":1.5,", "");
        assert!(
            matches!(err(&short), TreeError::MalformedOscillator { problem, .. } if problem.contains("period"))
        );
        let text = GOOD.replace("\"amplitude\":0.5", "\"amplitude\":\"big\"");
        assert!(
            matches!(err(&text), TreeError::MalformedOscillator { problem, .. } if problem.contains("amplitude"))
        );
        let extra = GOOD.replace("\"amplitude\":0.5", "\"amplitude\":0.5,\"gain\":2");
        assert!(
            matches!(err(&extra), TreeError::MalformedOscillator { problem, .. } if problem.contains("gain"))
        );
        let not_obj = GOOD.replace("{\"period\":1.5,\"phase\":0.25,\"amplitude\":0.5}", "[1.5]");
        assert!(matches!(
            err(&not_obj),
            TreeError::MalformedOscillator { .. }
        ));
        let unknown = GOOD.replace("\"rotation\":270", "\"rotation\":270,\"colour\":1");
        assert!(
            matches!(err(&unknown), TreeError::Body(BodyError::Json(m)) if m.contains("colour") && m.contains("core.left.front"))
        );
        let huge = GOOD.replace("1.5", "1e999");
        assert!(matches!(err(&huge), TreeError::Body(BodyError::Json(_))));
        // Body errors keep their types.
        let wheel = GOOD.replace("\"brick\"", "\"wheel\"");
        assert!(matches!(
            err(&wheel),
            TreeError::Body(BodyError::UnknownModule { .. })
        ));
    }

    #[test]
    fn awkward_floats_round_trip_bit_for_bit() {
        // 0.45412334225065315 reads back one ulp off without serde_json's float_roundtrip feature.
        let awkward = [
            0.45412334225065315,
            0.1 + 0.2,
            1.0 - f64::EPSILON / 2.0,
            0.25 + 1e-16,
            4.999999999999999,
        ];
        for x in awkward {
            let v = Value::from(x);
            let back: Value = serde_json::from_str(&v.to_string()).unwrap();
            assert_eq!(back.as_f64().unwrap().to_bits(), x.to_bits(), "{x:e}");
        }
    }
}
