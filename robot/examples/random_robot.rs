//! The first thing to run: a random tree-encoded robot for a seed — its genotype, its morphological
//! traits and its body file — or the traits of a body file.
//!
//! `cargo run --release -p robot --example random_robot -- --seed 7 [--json]`
//! `cargo run --release -p robot --example random_robot -- --body bodies/gecko.json`

use anyhow::{Context, Result};
use clap::Parser;
use robot::body::{self, Body, ModuleKind, Node};
use robot::rng::{Purpose, stream};
use robot::tree::Gene;
use robot::{Morphology, TreeGenome, TreeParams};
use serde_json::json;
use std::path::PathBuf;

/// Print a random robot of the tree encoding (paper defaults), or the traits of a body file.
#[derive(Parser)]
#[command(version)]
struct Args {
    /// Experiment seed; the robot is drawn from the stream (seed, genesis, generation 0, id 0).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
    /// Print the traits of this body file instead of a random robot.
    #[arg(long, value_name = "FILE", conflicts_with = "seed")]
    body: Option<PathBuf>,
}

fn main() -> Result<()> {
    let args = Args::parse();
    match &args.body {
        Some(path) => body_file(path, args.json),
        None => random_robot(args.seed, args.json),
    }
}

fn random_robot(seed: u64, as_json: bool) -> Result<()> {
    let params = TreeParams::default();
    let genome = TreeGenome::random(&params, &mut stream(seed, Purpose::Genesis, 0, 0));
    let phenotype = genome
        .decode(params.max_modules)
        .context("decoding the random genome")?;
    let traits = Morphology::of(&phenotype.body);
    if as_json {
        let out = json!({
            "seed": seed,
            "genotype": genome.to_value(),
            "traits": traits,
            "body": body::to_value(&genome.root),
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!("Random robot for seed {seed} (tree encoding, the paper's parameters)\n");
    println!("Genotype: the module tree; each joint carries oscillator genes");
    println!("(target = max_angle * amplitude * sin(2 pi (t / period - phase))).\n");
    print_tree(&genome.root, "core", "", "");
    println!();
    print_traits(&traits);
    println!("\nBody file (the phenotype's body, readable with --body):\n");
    println!("{}", body::to_json(&genome.root));
    Ok(())
}

fn body_file(path: &PathBuf, as_json: bool) -> Result<()> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let tree = body::from_json(&text).with_context(|| format!("reading {}", path.display()))?;
    let placed = Body::build(&tree).with_context(|| format!("building {}", path.display()))?;
    let traits = Morphology::of(&placed);
    if as_json {
        let out = json!({ "file": path.display().to_string(), "traits": traits });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!("Body {}\n", path.display());
        print_traits(&traits);
    }
    Ok(())
}

/// The tree, one module a line, with rotations and genes.
fn print_tree(node: &Node<Gene>, label: &str, first: &str, rest: &str) {
    let mut line = format!("{first}{label}");
    if node.kind != ModuleKind::Core {
        line.push_str(&format!(" ({} deg)", node.rotation.degrees()));
    }
    if let Some(o) = &node.payload {
        line.push_str(&format!(
            "  period {:.3} s, phase {:.3}, amplitude {:.3}",
            o.period, o.phase, o.amplitude
        ));
    }
    println!("{line}");
    let kids: Vec<_> = node.children().collect();
    for (k, (slot, child)) in kids.iter().enumerate() {
        let last = k + 1 == kids.len();
        let label = format!("{slot}: {}", child.kind);
        let (head, tail) = if last {
            ("`-- ", "    ")
        } else {
            ("|-- ", "|   ")
        };
        print_tree(
            child,
            &label,
            &format!("{rest}{head}"),
            &format!("{rest}{tail}"),
        );
    }
}

fn print_traits(t: &Morphology) {
    println!("Morphological traits:");
    println!(
        "  size        {:>7}   modules ({} joints, {} bricks, 1 core)",
        t.size, t.joints, t.bricks
    );
    println!(
        "  extent      {:>7}   cells (x * y * z)",
        format!("{}x{}x{}", t.extent[0], t.extent[1], t.extent[2])
    );
    println!(
        "  proportion  {:>7.3}   min/max of the x-y extents",
        t.proportion
    );
    println!(
        "  coverage    {:>7.3}   share of the bounding box filled",
        t.coverage
    );
    println!(
        "  limbs       {:>7.3}   leaves over the most a body this size can have",
        t.limbs
    );
    println!(
        "  symmetry    {:>7.3}   best mirror symmetry about a vertical plane through the core",
        t.symmetry
    );
    println!(
        "  branching   {:>7.3}   fully branched modules over the most possible",
        t.branching
    );
}
