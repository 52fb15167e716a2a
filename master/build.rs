//! Cargo does not notice a changed migration file by itself.

fn main() {
    println!("cargo:rerun-if-changed=migrations");
}
