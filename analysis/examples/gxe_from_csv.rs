//! The genotype-by-environment r_G of a study from its published dataset (`analysis export --out ...
//! --environments ...`, e.g. docs/study/gxe/data/, read by `analysis::db::read_published`), without the
//! databases: Falconer's cross-covariance estimator with its bootstrap interval (the report's table, which
//! checks that the dataset reads back into the same runs) and the bivariate animal model with its
//! profile-likelihood interval, both by the code the report runs, printed as a Markdown table.
//!
//! ```sh
//! cargo run --release -p analysis --example gxe_from_csv -- \
//!     docs/study/gxe/data/gxe-study.csv.gz docs/study/gxe/data/gxe-study-environments.csv.gz
//! ```
//!
//! The dataset has no crossover shares, so the animal model's A is the Mendelian one (the report's too).

use analysis::Trait;
use analysis::db::read_published;
use analysis::stats::animal::Inheritance;
use analysis::stats::bootstrap::BootstrapConfig;
use analysis::study::bivariate::animal_cross_environment;
use analysis::study::environments::{CrossEnvironment, animal_text, cross_environment, reading};
use analysis::study::genetic_correlations::Generations;
use std::path::Path;
use std::time::Instant;

fn falconer_text(c: &CrossEnvironment, x: &str, y: &str) -> String {
    c.pairs
        .iter()
        .find(|p| p.x == x && p.y == y)
        .map_or("-".into(), |p| match (p.r, p.interval) {
            (Some(r), Some((l, u))) => analysis::format::with_interval(r, l, u),
            _ => "not estimable".into(),
        })
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [individuals, environments] = &args[..] else {
        return Err("usage: gxe_from_csv INDIVIDUALS.csv.gz ENVIRONMENTS.csv.gz".into());
    };
    let d = read_published(Path::new(individuals), Some(Path::new(environments)))
        .map_err(|e| e.to_string())?;
    eprintln!(
        "{} runs, {} individuals, environments {:?}",
        d.runs.len(),
        d.runs
            .iter()
            .map(|r| r.generations.iter().flatten().count())
            .sum::<usize>(),
        d.environment_names()
    );
    let traits = [Trait::SPEED, "balance".parse().map_err(|e| format!("{e}"))?];
    let first = cross_environment(&d, &traits, Generations::First, &BootstrapConfig::default());
    let started = Instant::now();
    let animal = animal_cross_environment(&d, &traits, Inheritance::Mendelian, |p| {
        eprintln!(
            "{} {} {}–{}: {} ({} records, {:.1} s so far)",
            p.encoding,
            p.trait_.name(),
            p.x,
            p.y,
            animal_text(p),
            p.records,
            started.elapsed().as_secs_f64()
        );
    })
    .map_err(|e| e.to_string())?;
    println!(
        "| trait | encoding | environments | Falconer | animal model | difference | animal model h² | \
         ℓ ratio at r_G = 1 | factorisations |"
    );
    println!("|---|---|---|---|---|---:|---|---:|---:|");
    for c in &first {
        for a in animal
            .iter()
            .filter(|a| a.encoding == c.encoding && a.trait_ == c.trait_)
        {
            let (h2, lrt, factorisations) = match &a.fit {
                Ok(e) => (
                    format!("{:.2}, {:.2}", e.heritability[0], e.heritability[1]),
                    e.correlation.as_ref().map_or("-".into(), |g| {
                        format!("{:.2}", 2.0 * (e.log_likelihood - g.log_likelihood_at_one))
                    }),
                    e.factorisations.to_string(),
                ),
                Err(e) => (e.to_string(), "-".into(), "-".into()),
            };
            let falconer = c
                .pairs
                .iter()
                .find(|p| p.x == a.x && p.y == a.y)
                .and_then(|p| p.r);
            let difference = match (a.r(), falconer) {
                (Some(m), Some(f)) => format!("{:+.3}", m - f),
                _ => "-".into(),
            };
            println!(
                "| {} | {} | {}–{} | {} | {} | {difference} | {h2} | {lrt} | {factorisations} |",
                c.trait_.name(),
                c.encoding,
                a.x,
                a.y,
                falconer_text(c, &a.x, &a.y),
                animal_text(a),
            );
        }
    }
    println!();
    for line in reading(&first, &animal) {
        println!("{line}\n");
    }
    eprintln!(
        "the animal model: {:.1} s for {} fits",
        started.elapsed().as_secs_f64(),
        animal.len()
    );
    Ok(())
}
