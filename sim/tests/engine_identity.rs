//! The engine identity hashes the code, not the text: edits of comments, docs and layout leave it as it was,
//! and every edit of a token changes it. Exercised on the real sources it hashes.

#[path = "../build/code_only.rs"]
mod code_only;

use code_only::code_only;
use std::path::Path;

fn sources() -> Vec<(String, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let mut out = Vec::new();
    // The trees `sim/build.rs` hashes.
    let mut dirs: Vec<_> = [
        "robot/src",
        "evaluation/src",
        "sim/src",
        "vendor/rapier3d/src",
    ]
    .map(|t| root.join(t))
    .into();
    while let Some(d) = dirs.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                dirs.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push((
                    p.display().to_string(),
                    std::fs::read_to_string(&p).unwrap(),
                ));
            }
        }
    }
    assert!(out.len() > 100, "the hashed sources are where they were");
    out
}

/// A doc comment before every item and statement, a trailing comment after every `let`, those lines
/// re-indented: what a documentation pass does to a file. Only lines that open an item or a statement are
/// touched, so no string literal that spans lines is edited.
fn commented(src: &str) -> String {
    const OPENERS: [&str; 6] = ["fn ", "pub fn ", "pub(crate) fn ", "let ", "impl", "use "];
    let mut out = String::new();
    for line in src.lines() {
        let code = line.trim_start();
        if OPENERS.iter().any(|o| code.starts_with(o)) {
            out.push_str(
                "    /// A doc line, with \"quotes\", 'a lifetime and a /* nested */ block.\n",
            );
            out.push_str("\t  ");
            out.push_str(code);
            if code.starts_with("let ") && code.ends_with(';') {
                out.push_str(" // why this line is as it is");
            }
        } else {
            out.push_str(line);
        }
        out.push('\n');
    }
    out
}

#[test]
fn comments_docs_and_indentation_leave_the_code_as_it_was() {
    for (name, src) in sources() {
        assert_eq!(code_only(&src), code_only(&commented(&src)), "{name}");
    }
}

#[test]
fn every_source_keeps_tokens_after_its_comments_go() {
    for (name, src) in sources() {
        let code = code_only(&src);
        assert!(!code.contains("//!"), "{name}: a module doc survived");
        assert!(
            code.len() * 10 > src.len(),
            "{name}: most of the file vanished ({} of {} bytes)",
            code.len(),
            src.len()
        );
    }
}

#[test]
fn any_edit_of_a_token_changes_the_code() {
    let base = r##"
        fn f<'a>(x: &'a str) -> f64 {
            let q = '"'; // a quote character, not a string
            let s = "a // not a comment /* nor this */";
            let r = r#"raw "// still" a string"#;
            let e = '\'';
            x.len() as f64 * 1.5 + q as u8 as f64 + s.len() as f64 + r.len() as f64 + e as u8 as f64
        }
    "##;
    let edits = [
        ("1.5", "1.6"),
        ("x.len()", "x.len() + 1"),
        ("'\"'", "'#'"),
        ("a // not a comment", "a // not a remark"),
        ("/* nor this */", "/* nor that */"),
        ("\"// still\"", "\"// yet\""),
        ("'\\''", "'\\\\'"),
        ("fn f<'a>", "fn g<'a>"),
        ("let s", "let  mut s"),
    ];
    let code = code_only(base);
    for (from, to) in edits {
        assert!(base.contains(from), "{from}");
        assert_ne!(
            code,
            code_only(&base.replacen(from, to, 1)),
            "{from} -> {to}"
        );
    }
    // Only the trailing comment goes; the literals that look like comments stay.
    assert!(code.contains("'\"';"), "{code}");
    assert!(
        code.contains("\"a // not a comment /* nor this */\""),
        "{code}"
    );
    assert!(!code.contains("a quote character"), "{code}");
}

#[test]
fn a_comment_separates_tokens_as_whitespace_does() {
    assert_eq!(code_only("a/* c */b"), code_only("a b"));
    assert_ne!(code_only("a/* c */b"), code_only("ab"));
    assert_eq!(code_only("/* a /* nested */ comment */ x"), "x");
}
