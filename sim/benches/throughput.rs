//! Throughput: seconds per evaluation on one core, for the reference bodies and for growing random bodies.
//!
//! `cargo bench -p sim --bench throughput [-- --runs 7 --hz 120 --joints multibody --iters 4 --growth false]`
//!
//! Each reference body walks its fixed gait for the default 30 s; the median wall time of `--runs` runs is
//! reported with the real-time factor. Times are CPU seconds of the evaluating thread (Linux), so that other
//! work on a shared machine does not count; elsewhere they are wall seconds. Then random tree individuals of about 5, 10, 20 and 50 modules show
//! how the cost grows with body size. Everything runs on this one thread. The output ends with the rows of
//! docs/performance-simulation.md, "Throughput (reference bodies)".

mod common;

use bench_rows::Table;
use common::{
    Options, REFERENCE_BODIES, cpu_timed, describe, median, random_individual, reference,
    thread_cpu_seconds,
};
use robot::TreeParams;
use robot::brain::Phenotype;
use sim::{Physics, Settings, evaluate_with};
use std::time::Instant;

/// Revolve2 1.2.4 on MuJoCo, seconds per 30-s evaluation of these bodies on one core of the development
/// machine: the speed reference users compare with.
const REVOLVE2_SECONDS: (f64, f64) = (1.4, 1.8);

fn main() {
    let opts = Options::from_env();
    let physics = opts.physics();
    let settings = opts.settings();
    let runs: usize = opts.get("runs").unwrap_or(7);
    println!(
        "throughput: {}, step 1/{:.0} s, {} s per evaluation, median of {runs} runs, one thread, {} seconds",
        describe(&physics),
        1.0 / settings.timestep,
        settings.duration,
        if thread_cpu_seconds().is_some() {
            "CPU"
        } else {
            "wall"
        }
    );

    let mut medians = Vec::new();
    let mut table = Table::new(
        &format!(
            "| body | modules | joints | CPU s per {}-s evaluation | real-time factor |",
            settings.duration
        ),
        "|---|---:|---:|---:|---:|",
    );
    for name in REFERENCE_BODIES {
        let p = reference(name);
        let (m, wall) = time(&p, &settings, &physics, runs);
        medians.push(m);
        println!(
            "  {name:7} {:2} modules {:2} joints: {m:.4} s per evaluation (wall {wall:.4} s), real-time \
             factor {:5.0}x",
            p.body.size(),
            p.body.joint_count(),
            settings.duration / m
        );
        table.row(&[
            name.to_string(),
            p.body.size().to_string(),
            p.body.joint_count().to_string(),
            format!("{m:.3}"),
            format!("{:.0}x", settings.duration / m),
        ]);
    }
    let worst = medians.iter().copied().fold(0.0, f64::max);
    println!(
        "  slowest reference body {worst:.4} s: {:.1}-{:.1}x faster than Revolve2 on MuJoCo ({}-{} s)",
        REVOLVE2_SECONDS.0 / worst,
        REVOLVE2_SECONDS.1 / worst,
        REVOLVE2_SECONDS.0,
        REVOLVE2_SECONDS.1
    );

    // `--growth false` skips the growth, for quick comparisons of engine options.
    if opts.get("growth").unwrap_or(true) {
        growth(&settings, &physics, runs);
    }
    bench_rows::print(
        "docs/performance-simulation.md, \"Throughput (reference bodies)\"",
        &[&table],
    );
}

/// How the cost grows with body size: random tree individuals of about 5, 10, 20 and 50 modules.
fn growth(settings: &Settings, physics: &Physics, runs: usize) {
    println!("  cost by body size (random tree individuals, generation 0, seed 1):");
    for target in [5.0, 10.0, 20.0, 50.0] {
        let params = TreeParams {
            random_size_mean: target,
            random_size_sd: 0.0,
            ..TreeParams::default()
        };
        let bodies: Vec<Phenotype> = (0..5).map(|id| random_individual(1, id, &params)).collect();
        let mut times = Vec::new();
        for p in &bodies {
            times.push(time(p, settings, physics, runs.div_ceil(2)).0);
        }
        let mean = |f: fn(&Phenotype) -> usize| {
            bodies.iter().map(f).sum::<usize>() as f64 / bodies.len() as f64
        };
        println!(
            "    about {target:2.0} modules (mean {:4.1} modules, {:4.1} joints over {} bodies): median {:.4} s, \
             range {:.4}-{:.4} s",
            mean(|p| p.body.size()),
            mean(|p| p.body.joint_count()),
            bodies.len(),
            median(&times),
            times.iter().copied().fold(f64::INFINITY, f64::min),
            times.iter().copied().fold(0.0, f64::max)
        );
    }
}

/// Median time (s) of `runs` evaluations: CPU time of this thread where Linux reports it (other processes
/// share the machine, so wall time would count their work too), else wall time; and the median wall time.
/// A failed run is reported.
fn time(p: &Phenotype, settings: &Settings, physics: &Physics, runs: usize) -> (f64, f64) {
    let (mut t, mut w) = (Vec::with_capacity(runs), Vec::with_capacity(runs));
    for _ in 0..runs {
        let wall = Instant::now();
        let (r, cpu) = cpu_timed(|| evaluate_with(p, settings, physics));
        t.push(cpu);
        w.push(wall.elapsed().as_secs_f64());
        if let Err(f) = r {
            println!("    (a run failed: {f})");
        }
    }
    (median(&t), median(&w))
}
