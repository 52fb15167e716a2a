//! worker binary (filled by a later issue).
fn main() {}
