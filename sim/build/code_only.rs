//! The part of a Rust source that the compiler sees: comments (doc comments included) removed and every run
//! of whitespace made one space, string and character literals kept byte for byte.
//!
//! The engine identity hashes this instead of the file's bytes, so a comment, a doc or a re-indentation
//! leaves it as it was while any change to a token changes it. The lexer knows just enough of Rust to tell
//! a comment from the inside of a literal: strings (with escapes), raw strings (`r#"…"#`), character
//! literals (`'"'`, `'\''`) against lifetimes (`'a`), and nested block comments.

/// `src` without its comments, whitespace runs (a comment counts as whitespace) collapsed to one space.
pub fn code_only(src: &str) -> String {
    let s: Vec<char> = src.chars().collect();
    let mut out = String::with_capacity(src.len());
    let mut pending_space = false;
    let mut i = 0;
    while i < s.len() {
        let c = s[i];
        let next = s.get(i + 1).copied();
        if c.is_whitespace() {
            pending_space = true;
            i += 1;
            continue;
        }
        if c == '/' && next == Some('/') {
            while i < s.len() && s[i] != '\n' {
                i += 1;
            }
            pending_space = true;
            continue;
        }
        if c == '/' && next == Some('*') {
            i = block_comment_end(&s, i);
            pending_space = true;
            continue;
        }
        if pending_space && !out.is_empty() {
            out.push(' ');
        }
        pending_space = false;
        let end = if let Some(end) = raw_string_end(&s, i) {
            end
        } else if c == '"' {
            string_end(&s, i)
        } else if c == '\'' {
            char_literal_end(&s, i).unwrap_or(i + 1)
        } else if is_ident(c) {
            // A whole identifier at once, so that the `r` of `bar"` is never taken for a raw string's.
            let mut j = i;
            while j < s.len() && is_ident(s[j]) {
                j += 1;
            }
            j
        } else {
            i + 1
        };
        out.extend(&s[i..end]);
        i = end;
    }
    out
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// The index after the block comment opening at `start`; block comments nest. An unterminated one runs to
/// the end, as the compiler would refuse it anyway.
fn block_comment_end(s: &[char], start: usize) -> usize {
    let mut depth = 0;
    let mut i = start;
    while i < s.len() {
        if s[i] == '/' && s.get(i + 1) == Some(&'*') {
            depth += 1;
            i += 2;
        } else if s[i] == '*' && s.get(i + 1) == Some(&'/') {
            depth -= 1;
            i += 2;
            if depth == 0 {
                return i;
            }
        } else {
            i += 1;
        }
    }
    s.len()
}

/// The index after the string literal whose opening quote is at `start`.
fn string_end(s: &[char], start: usize) -> usize {
    let mut i = start + 1;
    while i < s.len() {
        match s[i] {
            '\\' => i += 2,
            '"' => return i + 1,
            _ => i += 1,
        }
    }
    s.len()
}

/// The index after a raw string (`r"…"`, `r#"…"#`, `br#"…"#`, `cr"…"`) starting at `start`, if one does.
fn raw_string_end(s: &[char], start: usize) -> Option<usize> {
    let mut i = start;
    if matches!(s[i], 'b' | 'c') {
        i += 1;
    }
    if s.get(i) != Some(&'r') {
        return None;
    }
    i += 1;
    let mut hashes = 0;
    while s.get(i) == Some(&'#') {
        hashes += 1;
        i += 1;
    }
    if s.get(i) != Some(&'"') {
        return None;
    }
    i += 1;
    while i < s.len() {
        if s[i] == '"' && (1..=hashes).all(|k| s.get(i + k) == Some(&'#')) {
            return Some(i + 1 + hashes);
        }
        i += 1;
    }
    Some(s.len())
}

/// The index after the character literal opening at `start` (`'x'`, `'\n'`, `'\u{1F600}'`), or `None` when
/// the quote opens a lifetime or a label.
fn char_literal_end(s: &[char], start: usize) -> Option<usize> {
    match s.get(start + 1)? {
        '\\' => {
            let mut i = start + 3;
            while i < s.len() && s[i] != '\'' {
                i += 1;
            }
            Some((i + 1).min(s.len()))
        }
        _ if s.get(start + 2) == Some(&'\'') => Some(start + 3),
        _ => None,
    }
}
