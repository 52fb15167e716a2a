//! Writes a synthetic heredity database (the master's schema, made-up robots) for trying the analysis
//! without running an experiment.
//!
//! `cargo run -p analysis --example synthetic_db -- OUT.sqlite [tree|lsystem|both] [RUNS] [POPULATION] [GENERATIONS]`

#[path = "../tests/common/synthetic.rs"]
mod synthetic;

use std::path::PathBuf;

#[tokio::main(flavor = "current_thread")]
async fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(out) = args.first().map(PathBuf::from) else {
        anyhow::bail!(
            "usage: synthetic_db OUT.sqlite [tree|lsystem|both] [RUNS] [POPULATION] [GENERATIONS]"
        );
    };
    let which = args.get(1).map_or("both", String::as_str);
    let number = |k: usize, default: u32| -> anyhow::Result<u32> {
        args.get(k).map_or(Ok(default), |s| {
            s.parse()
                .map_err(|_| anyhow::anyhow!("argument {k} ({s:?}) is not a count"))
        })
    };
    let (runs, population, generations) = (number(2, 3)?, number(3, 24)?, number(4, 10)?);
    let shape = |mut s: synthetic::Spec| {
        s.population = population;
        s.generations = generations;
        s
    };
    let specs = match which {
        "tree" => vec![shape(synthetic::Spec::tree(runs))],
        "lsystem" => vec![shape(synthetic::Spec::lsystem(runs))],
        "both" => vec![
            shape(synthetic::Spec::tree(runs)),
            shape(synthetic::Spec::lsystem(runs)),
        ],
        other => anyhow::bail!("unknown encoding {other:?}: use tree, lsystem or both"),
    };
    if out.exists() {
        anyhow::bail!("{} exists; remove it first", out.display());
    }
    synthetic::write_database(&out, &specs).await;
    println!("wrote {}", out.display());
    Ok(())
}
