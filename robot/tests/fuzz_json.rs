//! Fuzzing the body and genome file readers: arbitrary text and damaged copies of valid files must give
//! errors, never panics, and whatever they accept must be safe to decode and vary.

use proptest::prelude::*;
use robot::body::{self, Body};
use robot::brain::reference_gait;
use robot::rng::{Purpose, stream};
use robot::{TreeGenome, TreeParams};
use serde_json::{Value, json};
use std::sync::OnceLock;

/// The reference bodies and a few genome files: the seeds that edits damage.
fn corpus() -> &'static [String] {
    static CORPUS: OnceLock<Vec<String>> = OnceLock::new();
    CORPUS.get_or_init(|| {
        let mut out = Vec::new();
        for name in ["ant", "gecko", "snake", "spider"] {
            let path = format!("{}/../bodies/{name}.json", env!("CARGO_MANIFEST_DIR"));
            let text = std::fs::read_to_string(&path).expect("reference body");
            let tree = body::from_json(&text).expect("reference body parses");
            let joints = Body::build(&tree)
                .expect("reference body builds")
                .joint_count();
            let genome = TreeGenome::from_body(&tree, &reference_gait(joints)).expect("gait fits");
            out.push(genome.to_json());
            out.push(text);
        }
        for id in 0..4 {
            let g = TreeGenome::random(
                &TreeParams::default(),
                &mut stream(99, Purpose::Genesis, 0, id),
            );
            // Compact as well as pretty, so edits hit structure rather than whitespace.
            out.push(g.to_value().to_string());
        }
        out
    })
}

/// Feeds `text` to every reader; whatever is accepted goes on through decoding and variation.
fn feed(text: &str) {
    if let Ok(tree) = body::from_json(text) {
        let _ = Body::build(&tree);
        let _ = TreeGenome::from_body(&tree, &reference_gait(3));
    }
    if let Ok(g) = TreeGenome::from_json(text) {
        let _ = g.decode(50);
        let params = TreeParams {
            p_delete_subtree: 1.0,
            p_add_module: 1.0,
            p_duplicate_subtree: 1.0,
            p_swap_subtrees: 1.0,
            p_perturb_oscillators: 1.0,
            ..TreeParams::default()
        };
        let m = g.mutate(&params, &mut stream(1, Purpose::Mutation, 0, 0));
        let _ = g.crossover(&m, &params, &mut stream(1, Purpose::Crossover, 0, 0));
        let _ = TreeGenome::from_json(&m.to_json());
    }
}

/// One damage to a byte string.
#[derive(Debug, Clone)]
enum Edit {
    Replace(usize, u8),
    Insert(usize, u8),
    Delete(usize),
    /// Copies a span to another place: duplicated keys, nested objects, unbalanced brackets.
    Splice(usize, usize, usize),
    /// Puts a JSON-significant token somewhere.
    Token(usize, usize),
}

const TOKENS: &[&str] = &[
    "{",
    "}",
    "[",
    "]",
    ",",
    ":",
    "\"",
    "null",
    "true",
    "-1",
    "45",
    "1e999",
    "-0",
    "0.5",
    "NaN",
    "\"core\"",
    "\"brick\"",
    "\"joint\"",
    "\"wheel\"",
    "\"up\"",
    "\"back\"",
    "\"rotation\"",
    "\"children\"",
    "\"oscillator\"",
    "\"period\"",
    "\"phase\"",
    "\"amplitude\"",
    "\\u0000",
    "\u{fffd}",
];

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Replace(i, b)),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Insert(i, b)),
        any::<usize>().prop_map(Edit::Delete),
        (any::<usize>(), 0usize..64, any::<usize>()).prop_map(|(a, n, to)| Edit::Splice(a, n, to)),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(i, t)| Edit::Token(i, t)),
    ]
}

fn damage(text: &str, edits: &[Edit]) -> String {
    let mut b = text.as_bytes().to_vec();
    for e in edits {
        let n = b.len().max(1);
        match *e {
            Edit::Replace(i, x) if !b.is_empty() => b[i % n] = x,
            Edit::Insert(i, x) => b.insert(i % (b.len() + 1), x),
            Edit::Delete(i) if !b.is_empty() => {
                b.remove(i % n);
            }
            Edit::Splice(from, len, to) if !b.is_empty() => {
                let start = from % n;
                let end = (start + len).min(b.len());
                let span = b[start..end].to_vec();
                let at = to % (b.len() + 1);
                b.splice(at..at, span);
            }
            Edit::Token(i, t) => {
                let at = i % (b.len() + 1);
                b.splice(at..at, TOKENS[t].bytes());
            }
            _ => {}
        }
    }
    String::from_utf8_lossy(&b).into_owned()
}

/// JSON pointers of every value inside `v`, `v` itself first.
fn pointers(v: &Value, at: String, out: &mut Vec<String>) {
    out.push(at.clone());
    match v {
        Value::Object(m) => {
            for (k, c) in m {
                pointers(
                    c,
                    format!("{at}/{}", k.replace('~', "~0").replace('/', "~1")),
                    out,
                );
            }
        }
        Value::Array(a) => {
            for (i, c) in a.iter().enumerate() {
                pointers(c, format!("{at}/{i}"), out);
            }
        }
        _ => {}
    }
}

/// Values that are well-formed JSON but wrong in some way the readers must name.
fn replacements() -> Vec<Value> {
    vec![
        Value::Null,
        json!(true),
        json!(0),
        json!(-1),
        json!(45),
        json!(90),
        json!(360),
        json!(1e308),
        json!(-0.0),
        json!(0.9999999999999999),
        json!(5.000000000000001),
        json!(0.2499999999999999),
        json!(u64::MAX),
        json!(i64::MIN),
        json!("core"),
        json!("brick"),
        json!("joint"),
        json!("wheel"),
        json!(""),
        json!({}),
        json!([]),
        json!([1, 2]),
        json!({"module": "core"}),
        json!({"module": "joint", "rotation": 0}),
        json!({"module": "brick", "rotation": 90, "oscillator": {"period": 1, "phase": 0, "amplitude": 1}}),
        json!({"period": 1, "phase": 0, "amplitude": 1}),
        json!({"period": 1, "phase": 0}),
    ]
}

const KEYS: &[&str] = &[
    "front",
    "left",
    "right",
    "back",
    "up",
    "module",
    "rotation",
    "children",
    "oscillator",
    "period",
    "phase",
    "amplitude",
    "colour",
];

/// One well-formed damage to a parsed file.
#[derive(Debug, Clone)]
enum ValueEdit {
    /// Puts a replacement value at a node.
    Replace(usize, usize),
    /// Copies one node over another: repeated limbs, cores below the root, deep nesting.
    Copy(usize, usize),
    /// Removes a key from the object holding a node.
    Remove(usize),
    /// Adds a key (with a replacement value) to an object.
    Add(usize, usize, usize),
}

fn value_edit() -> impl Strategy<Value = ValueEdit> {
    prop_oneof![
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| ValueEdit::Replace(a, b)),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| ValueEdit::Copy(a, b)),
        any::<usize>().prop_map(ValueEdit::Remove),
        (any::<usize>(), any::<usize>(), any::<usize>())
            .prop_map(|(a, k, v)| ValueEdit::Add(a, k, v)),
    ]
}

fn damage_value(mut v: Value, edits: &[ValueEdit]) -> Value {
    let reps = replacements();
    for e in edits {
        let mut ptrs = Vec::new();
        pointers(&v, String::new(), &mut ptrs);
        let at = |i: usize| ptrs[i % ptrs.len()].clone();
        match *e {
            ValueEdit::Replace(i, r) => {
                if let Some(slot) = v.pointer_mut(&at(i)) {
                    *slot = reps[r % reps.len()].clone();
                }
            }
            ValueEdit::Copy(from, to) => {
                let src = v.pointer(&at(from)).cloned();
                if let (Some(src), Some(slot)) = (src, v.pointer_mut(&at(to))) {
                    *slot = src;
                }
            }
            ValueEdit::Remove(i) => {
                let p = at(i);
                if let Some((parent, key)) = p.rsplit_once('/')
                    && let Some(Value::Object(m)) = v.pointer_mut(parent)
                {
                    m.remove(&key.replace("~1", "/").replace("~0", "~"));
                }
            }
            ValueEdit::Add(i, k, r) => {
                if let Some(Value::Object(m)) = v.pointer_mut(&at(i)) {
                    m.insert(KEYS[k % KEYS.len()].into(), reps[r % reps.len()].clone());
                }
            }
        }
    }
    v
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn arbitrary_text_never_panics(text in any::<String>()) {
        feed(&text);
    }

    #[test]
    fn json_shaped_text_never_panics(text in "[{}\\[\\]:,\" a-z0-9.eE+-]{0,120}") {
        feed(&text);
    }

    #[test]
    fn damaged_files_never_panic(which in any::<usize>(), edits in prop::collection::vec(edit(), 1..4)) {
        let files = corpus();
        feed(&damage(&files[which % files.len()], &edits));
    }

    #[test]
    fn well_formed_but_wrong_files_never_panic(
        which in any::<usize>(),
        edits in prop::collection::vec(value_edit(), 1..6),
    ) {
        let files = corpus();
        let v: Value = serde_json::from_str(&files[which % files.len()]).expect("corpus parses");
        let damaged = damage_value(v, &edits);
        feed(&damaged.to_string());
        // Values straight from the edit, skipping the text parser's limits.
        let _ = body::from_value(&damaged);
        let _ = TreeGenome::from_value(&damaged);
    }
}

#[test]
fn the_corpus_itself_reads_back() {
    for text in corpus() {
        assert!(body::from_json(text).is_ok() || TreeGenome::from_json(text).is_ok());
    }
}
