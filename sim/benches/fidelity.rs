//! Fidelity gate: does the default physics step rank robots like a step four times smaller?
//!
//! `cargo bench -p sim --bench fidelity [-- --hz 60 --joints multibody --iters 4 --threads 2 --count 100]`
//!
//! Over `--count` random tree individuals (generation 0 of seed `--seed`, the tree encoding's defaults),
//! speed is measured at the step and at a quarter of it; Spearman's rank correlation must reach 0.9.
//! Then each reference body with the fixed gait must neither fail, sink nor fly off at the step.
//! Engine options: `--joints`, `--iters`, `--pgs`, `--friction-in-bias`, `--length-unit`; `--csv PATH` writes every pair; `--fine-hz` replaces the
//! quarter step (e.g. `--hz 240 --fine-hz 241` measures how chaotic the robots are, whatever the step).

mod common;

use common::{
    Options, REFERENCE_BODIES, describe, median, par_map, random_individual, reference, spearman,
};
use robot::TreeParams;
use sim::{Evaluation, Settings, SimFailure, evaluate_with};
use std::time::Instant;

/// Required rank correlation (issue 3).
const GATE: f64 = 0.9;
/// Highest the core may be lifted by its own legs (m) before we call it flying off: ten core heights.
const FLY_OFF_Z: f64 = 0.45;
/// Lowest the core centre may go (m): it is 0.0225 above its bottom face, so this is 1.25 cm into the ground.
const SINK_Z: f64 = 0.01;

fn main() {
    let opts = Options::from_env();
    let physics = opts.physics();
    let coarse = opts.settings();
    // `--fine-hz` replaces the quarter step, e.g. to measure the chaos floor between two nearly equal steps.
    let fine = Settings {
        timestep: opts
            .get::<f64>("fine-hz")
            .map_or(coarse.timestep / 4.0, |hz| 1.0 / hz),
        ..coarse.clone()
    };
    let count: usize = opts.get("count").unwrap_or(100);
    let seed: u64 = opts.get("seed").unwrap_or(1);
    let threads: usize = opts.get("threads").unwrap_or(1);
    println!(
        "fidelity: {count} random tree individuals (seed {seed}), {}, step 1/{:.0} s vs 1/{:.0} s, {} s each",
        describe(&physics),
        1.0 / coarse.timestep,
        1.0 / fine.timestep,
        coarse.duration
    );

    let params = TreeParams::default();
    let started = Instant::now();
    let results = par_map(count, threads, |i| {
        let p = random_individual(seed, i as u64, &params);
        let a = evaluate_with(&p, &coarse, &physics);
        let b = evaluate_with(&p, &fine, &physics);
        (p.body.size(), p.body.joint_count(), a, b)
    });
    let mut pairs = Vec::new();
    let mut worst = Vec::new();
    let mut failures = 0;
    for (i, (size, joints, a, b)) in results.iter().enumerate() {
        match (a, b) {
            (Ok(a), Ok(b)) => {
                pairs.push((a.traits.speed, b.traits.speed));
                worst.push((i, *size, *joints, a.traits.speed, b.traits.speed));
            }
            _ => {
                failures += 1;
                println!(
                    "  individual {i} ({size} modules, {joints} joints) failed: coarse {}, fine {}",
                    outcome(a),
                    outcome(b)
                );
            }
        }
    }
    if let Some(path) = opts.get::<String>("csv") {
        let mut csv = String::from("individual,modules,joints,coarse_cm_s,fine_cm_s\n");
        for (i, size, joints, a, b) in &worst {
            csv.push_str(&format!("{i},{size},{joints},{a},{b}\n"));
        }
        std::fs::write(&path, csv).unwrap_or_else(|e| panic!("{path}: {e}"));
    }
    worst.sort_by(|x, y| (y.3 - y.4).abs().total_cmp(&(x.3 - x.4).abs()));
    for (i, size, joints, a, b) in worst.iter().take(5) {
        println!(
            "  largest difference: individual {i} ({size} modules, {joints} joints): {a:.3} vs {b:.3} cm/s"
        );
    }
    let (sa, sb): (Vec<f64>, Vec<f64>) = pairs.iter().copied().unzip();
    let rho = spearman(&sa, &sb);
    let abs_diff: Vec<f64> = pairs.iter().map(|(a, b)| (a - b).abs()).collect();
    println!(
        "  speed cm/s: median coarse {:.3}, median fine {:.3}, median |difference| {:.3}, max coarse {:.2}, \
         max fine {:.2}",
        median(&sa),
        median(&sb),
        median(&abs_diff),
        sa.iter().copied().fold(0.0, f64::max),
        sb.iter().copied().fold(0.0, f64::max)
    );
    println!(
        "  Spearman rho = {rho:.3} over {} pairs ({failures} failed runs) -> {} (gate {GATE}), {:.1} s wall",
        pairs.len(),
        if rho >= GATE { "PASS" } else { "FAIL" },
        started.elapsed().as_secs_f64()
    );

    let mut bodies_ok = true;
    // Dense samples, so that a brief hop or dip shows in the core's height range.
    let recorded = Settings {
        record_trajectory: true,
        sample_rate: (1.0 / coarse.timestep).min(100.0),
        ..coarse.clone()
    };
    for name in REFERENCE_BODIES {
        let r = evaluate_with(&reference(name), &recorded, &physics);
        match &r {
            Ok(e) => {
                let (lo, hi) = core_height_range(e);
                let finite = e.traits.speed.is_finite()
                    && e.traits.balance.is_finite()
                    && e.trajectory
                        .iter()
                        .all(|p| p.position.iter().chain(&p.rpy).all(|v| v.is_finite()));
                let ok = finite && lo > SINK_Z && hi < FLY_OFF_Z;
                bodies_ok &= ok;
                println!(
                    "  {name:7} speed {:6.3} cm/s, balance {:.3}, core z in [{lo:.4}, {hi:.4}] m, finite {finite} -> {}",
                    e.traits.speed,
                    e.traits.balance,
                    if ok { "ok" } else { "FAIL" }
                );
            }
            Err(f) => {
                bodies_ok = false;
                println!("  {name:7} FAILED: {f}");
            }
        }
    }
    println!(
        "  reference bodies: {}",
        if bodies_ok { "PASS" } else { "FAIL" }
    );
}

fn outcome(r: &Result<Evaluation, SimFailure>) -> String {
    match r {
        Ok(e) => format!("{:.3} cm/s", e.traits.speed),
        Err(f) => f.to_string(),
    }
}

fn core_height_range(e: &Evaluation) -> (f64, f64) {
    e.trajectory
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.position[2]), hi.max(p.position[2]))
        })
}
