//! Fidelity gate: does the default physics rank and measure moving robots like a converged reference?
//!
//! `cargo bench -p sim --bench fidelity [-- --threads 2 --hz 240 --iters 2 ... --reference-hz 2000
//! --reference-solve forward|symmetric --reference-repeats 2 --candidate-repeats 2 --random 50 --dump FILE
//! --export-models DIR]` (`--dump` writes every robot's speeds as TSV, `--export-models` every robot as an
//! MJCF model and gait for `benches/mujoco/cross_engine.py`)
//!
//! The reference is the engine without approximation ([`common::reference_physics`]: the mass matrix at every
//! substep, 2 substeps x 4 sweeps) at `--reference-hz` (2000 steps per second); it is converged when
//! halving its step no longer changes the ranks, which the gate measures (Spearman's rho between the
//! reference and half its step, on every `--halving-every`-th (7th) robot of the moving sample, since
//! the half step costs twice the reference). The candidate is the default physics, or the engine options given (as in
//! the other benches). Samples, each robot simulated for 30 s:
//!
//! - the four reference bodies under seven gaits (the reference wave, other phase lags, periods and an
//!   amplitude, every joint in phase);
//! - the evolved fixture: the last generation of a paper-setup run of each encoding, driven by its own genes
//!   (`benches/fixtures/`);
//! - `--random` random generation-0 tree robots, reported apart (most hardly move).
//!
//! The candidate also runs at a step 0.01 % longer: what that changes is the robots' own sensitivity, one
//! evaluation's noise, which bounds the rho any physics can reach against a reference that has noise too.
//! The reference has that noise as well: `--reference-repeats K` (2) also runs the moving sample's
//! reference at steps 0.01 %, 0.02 %, ... longer, measures the reference's own noise, and judges the
//! candidate against the mean of the K reference evaluations, a better estimate of what the robot does than
//! any one of them (`--reference-repeats 1`: against the reference alone, as before 2026-12-17).
//! `--candidate-repeats K` (2) also prints the mean of K candidate evaluations (steps 0.01 %, 0.02 %, ...
//! longer; the second is the nudged run) against it: what averaging evaluations would buy, at K times the
//! cost. The gate itself judges one evaluation, which is what a study runs.
//!
//! The gate: rho >= 0.9 against the (mean) reference over the moving sample (gaits + evolved) and over the
//! evolved fixture alone; median relative speed error < 15 % over robots faster than 0.5 cm/s at the
//! reference; the spider with every joint in phase (a body and gait with four-fold symmetry, whose exact
//! motion goes nowhere) drifts less than a tenth of its travelling-wave speed; and the reference bodies stay
//! on the ground and finite. Reference speeds are kept in `benches/fixtures/fidelity-reference.tsv`
//! (committed) so that candidate physics can be compared without re-running the reference (`--fresh`
//! recomputes it; commit the file again after an engine change).

mod common;

use common::{
    GAITS, Options, REFERENCE_BODIES, ReferenceSolve, bootstrap, describe, evolved, fingerprint,
    fixture_path, median, par_map, random_individual, reference, reference_physics, spearman,
    with_gait,
};
use robot::TreeParams;
use robot::brain::Phenotype;
use sim::{Evaluation, Physics, Settings, evaluate_with};
use std::collections::HashMap;
use std::time::Instant;

/// Required rank correlation against the reference.
const GATE_RHO: f64 = 0.9;
/// Required median relative speed error against the reference, over robots faster than [`MOVING`].
const GATE_ERROR: f64 = 0.15;
/// Speed (cm/s) above which a robot counts for the relative error.
const MOVING: f64 = 0.5;
/// Largest drift of a symmetric gait, as a share of the same body's travelling-wave speed.
const GATE_DRIFT: f64 = 0.1;
/// Highest the core may be lifted by its own legs (m) before we call it flying off: ten core heights.
const FLY_OFF_Z: f64 = 0.45;
/// Lowest the core centre may go (m): it is 0.0225 above its bottom face, so this is 1.25 cm into the ground.
const SINK_Z: f64 = 0.01;

/// Which part of the sample a robot belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Group {
    Gait,
    EvolvedTree,
    EvolvedLSystem,
    Random,
}

impl Group {
    /// One of the evolved fixture's two encodings.
    fn is_evolved(self) -> bool {
        matches!(self, Group::EvolvedTree | Group::EvolvedLSystem)
    }
}

/// Which robots of the sample a figure is over.
type Filter<'a> = Box<dyn Fn(usize) -> bool + 'a>;

struct Robot {
    name: String,
    group: Group,
    phenotype: Phenotype,
}

fn sample(random: usize) -> Vec<Robot> {
    let mut v = Vec::new();
    for body in REFERENCE_BODIES {
        for gait in &GAITS {
            v.push(Robot {
                name: format!("{body}/{}", gait.name),
                group: Group::Gait,
                phenotype: with_gait(body, gait),
            });
        }
    }
    for (encoding, group) in [
        ("tree", Group::EvolvedTree),
        ("lsystem", Group::EvolvedLSystem),
    ] {
        for (name, phenotype) in evolved(encoding) {
            v.push(Robot {
                name,
                group,
                phenotype,
            });
        }
    }
    let params = TreeParams::default();
    for id in 0..random {
        v.push(Robot {
            name: format!("random-{id}"),
            group: Group::Random,
            phenotype: random_individual(1, id as u64, &params),
        });
    }
    v
}

/// Speed (cm/s, NaN for a failed run) and CPU seconds (wall where Linux does not say) of one evaluation.
fn run(p: &Phenotype, settings: &Settings, physics: &Physics) -> (f64, f64) {
    common::cpu_timed(|| evaluate_with(p, settings, physics).map_or(f64::NAN, |e| e.traits.speed))
}

/// Reference speeds computed earlier, keyed by robot (name and fingerprint), step and engine description.
struct Cache {
    path: std::path::PathBuf,
    speeds: HashMap<String, f64>,
}

impl Cache {
    fn open(fresh: bool) -> Cache {
        // Committed beside the other fixtures: the reference takes an hour and a half on two cores, and
        // its keys (robot fingerprint, step, engine) keep a stale entry from ever being used.
        let path = fixture_path("fidelity-reference.tsv");
        let speeds = if fresh {
            HashMap::new()
        } else {
            std::fs::read_to_string(&path)
                .unwrap_or_default()
                .lines()
                .filter_map(|l| {
                    let (k, v) = l.rsplit_once('\t')?;
                    Some((k.to_string(), v.parse().ok()?))
                })
                .collect()
        };
        Cache { path, speeds }
    }

    fn key(robot: &Robot, hz: f64, physics: &Physics) -> String {
        format!(
            "{}#{:016x}\t{hz}\t{}",
            robot.name,
            fingerprint(&robot.phenotype),
            describe(physics)
        )
    }

    fn save(&self) {
        let mut lines: Vec<String> = self
            .speeds
            .iter()
            .map(|(k, v)| format!("{k}\t{v}"))
            .collect();
        lines.sort();
        let _ = std::fs::create_dir_all(self.path.parent().unwrap());
        if let Err(e) = std::fs::write(&self.path, lines.join("\n") + "\n") {
            println!(
                "  (could not save the reference cache {}: {e})",
                self.path.display()
            );
        }
    }
}

/// Speeds at `hz` with the reference engine of the robots `which` (NaN for the others), from the cache where
/// it has them.
fn reference_speeds(
    robots: &[Robot],
    which: &[usize],
    (hz, physics): (f64, &Physics),
    threads: usize,
    cache: &mut Cache,
) -> Vec<f64> {
    let settings = Settings {
        timestep: 1.0 / hz,
        ..Settings::default()
    };
    let key = |i: usize| Cache::key(&robots[i], hz, physics);
    let missing: Vec<usize> = which
        .iter()
        .copied()
        .filter(|&i| !cache.speeds.contains_key(&key(i)))
        .collect();
    if !missing.is_empty() {
        let started = Instant::now();
        let speeds = par_map(missing.len(), threads, |k| {
            run(&robots[missing[k]].phenotype, &settings, physics).0
        });
        for (&i, s) in missing.iter().zip(speeds) {
            cache.speeds.insert(key(i), s);
        }
        cache.save();
        println!(
            "  reference at 1/{hz} s: {} robots simulated in {:.0} s wall",
            missing.len(),
            started.elapsed().as_secs_f64()
        );
    }
    let mut speeds = vec![f64::NAN; robots.len()];
    for &i in which {
        speeds[i] = cache.speeds[&key(i)];
    }
    speeds
}

/// Spearman's rho over the pairs where both runs finished.
fn rho(a: &[f64], b: &[f64], keep: impl Fn(usize) -> bool) -> (f64, usize) {
    let (x, y): (Vec<f64>, Vec<f64>) = (0..a.len())
        .filter(|&i| keep(i) && a[i].is_finite() && b[i].is_finite())
        .map(|i| (a[i], b[i]))
        .unzip();
    (spearman(&x, &y), x.len())
}

/// |other - reference| / reference for the robots `keep` takes that are faster than [`MOVING`] at the reference
/// and finished in `other`.
fn relative_changes(reference: &[f64], other: &[f64], keep: impl Fn(usize) -> bool) -> Vec<f64> {
    (0..reference.len())
        .filter(|&i| keep(i) && reference[i] > MOVING && other[i].is_finite())
        .map(|i| (other[i] - reference[i]).abs() / reference[i])
        .collect()
}

/// Every robot's speed under the four runs the noise correction needs.
struct Runs<'a> {
    candidate: &'a [f64],
    candidate_nudged: &'a [f64],
    reference: &'a [f64],
    reference_nudged: &'a [f64],
    /// The mean of the reference's `evaluations` evaluations, which the candidate is judged against.
    judged: &'a [f64],
    evaluations: usize,
}

impl Runs<'_> {
    /// rho(candidate, judged) divided by the square root of both reliabilities: the candidate's from its
    /// nudged run, the mean reference's from the reference's nudged run by Spearman-Brown. `sample` may
    /// repeat robots (a bootstrap resample).
    fn noise_corrected(&self, sample: &[usize]) -> f64 {
        let pick = |v: &[f64]| -> Vec<f64> { sample.iter().map(|&i| v[i]).collect() };
        let r = |a: &[f64], b: &[f64]| rho(&pick(a), &pick(b), |_| true).0;
        let candidate = r(self.candidate, self.candidate_nudged);
        let single = r(self.reference, self.reference_nudged);
        let of_mean = spearman_brown(single, self.evaluations);
        r(self.candidate, self.judged) / (candidate * of_mean).sqrt()
    }
}

/// Robot `i`'s mean speed over `runs`.
fn mean_of(runs: &[&[f64]], i: usize) -> f64 {
    runs.iter().map(|r| r[i]).sum::<f64>() / runs.len() as f64
}

/// The reliability of the mean of `k` evaluations that each repeat with reliability `r` (Spearman-Brown:
/// `k r / (1 + (k - 1) r)`).
fn spearman_brown(r: f64, k: usize) -> f64 {
    let k = k as f64;
    k * r / (1.0 + (k - 1.0) * r)
}

fn verdict(ok: bool) -> &'static str {
    if ok { "PASS" } else { "FAIL" }
}

/// Writes every robot's speeds (cm/s; NaN where not simulated) as TSV, so that other figures can be
/// computed from them: the reference, at half its step, the candidate, the candidate nudged, the
/// candidate's CPU seconds per evaluation, and the reference's repeats at nudged steps.
fn dump(
    path: &str,
    robots: &[Robot],
    [reference, halved, candidate, nudged, cpu]: [&[f64]; 5],
    repeats: &[Vec<f64>],
) {
    let mut text = String::from(
        "name\tgroup\treference\treference_halved\tcandidate\tcandidate_nudged\tcandidate_cpu_s",
    );
    for k in 1..=repeats.len() {
        text += &format!("\treference_nudged_{k}");
    }
    text += "\n";
    for (i, r) in robots.iter().enumerate() {
        text += &format!(
            "{}\t{:?}\t{}\t{}\t{}\t{}\t{}",
            r.name, r.group, reference[i], halved[i], candidate[i], nudged[i], cpu[i]
        );
        for repeat in repeats {
            text += &format!("\t{}", repeat[i]);
        }
        text += "\n";
    }
    std::fs::write(path, text).unwrap_or_else(|e| panic!("{path}: {e}"));
    println!("  wrote every robot's speeds to {path}");
}

fn main() {
    let opts = Options::from_env();
    let physics = opts.physics();
    let candidate = opts.settings();
    let threads: usize = opts.get("threads").unwrap_or(1);
    let reference_hz: f64 = opts.get("reference-hz").unwrap_or(2000.0);
    let random: usize = opts.get("random").unwrap_or(50);
    let solve: ReferenceSolve = opts
        .get("reference-solve")
        .unwrap_or(ReferenceSolve::Forward);
    let reference_engine = reference_physics(solve);
    let mut cache = Cache::open(opts.get("fresh").unwrap_or(false));
    let robots = sample(random);
    println!(
        "fidelity: candidate {}, step 1/{:.0} s; reference: {} at 1/{reference_hz} s, checked at 1/{} s; {} \
         robots, {} s each",
        describe(&physics),
        1.0 / candidate.timestep,
        describe(&reference_engine),
        2.0 * reference_hz,
        robots.len(),
        candidate.duration
    );

    let all: Vec<usize> = (0..robots.len()).collect();
    let reference = reference_speeds(
        &robots,
        &all,
        (reference_hz, &reference_engine),
        threads,
        &mut cache,
    );
    let moving = |i: usize| robots[i].group != Group::Random;
    // The halving check runs on every `--halving-every`-th robot of the moving sample (its cost is twice the
    // reference's); the others' entries stay NaN.
    let every: usize = opts.get("halving-every").unwrap_or(7);
    let checked: Vec<usize> = all
        .iter()
        .copied()
        .filter(|&i| moving(i))
        .step_by(every.max(1))
        .collect();
    let halved = reference_speeds(
        &robots,
        &checked,
        (2.0 * reference_hz, &reference_engine),
        threads,
        &mut cache,
    );

    // The reference's own noise: the moving sample again at steps 0.01 %, 0.02 %, ... longer (random
    // generation-0 robots repeat exactly, so they are left out); the candidate is judged against the mean.
    let repeat_count: usize = opts.get("reference-repeats").unwrap_or(2);
    let moving_robots: Vec<usize> = all.iter().copied().filter(|&i| moving(i)).collect();
    let mut repeats = Vec::new();
    for k in 1..repeat_count.max(1) {
        let hz = reference_hz / (1.0 + 1e-4 * k as f64);
        repeats.push(reference_speeds(
            &robots,
            &moving_robots,
            (hz, &reference_engine),
            threads,
            &mut cache,
        ));
    }
    let reference_runs: Vec<&[f64]> = std::iter::once(&reference[..])
        .chain(repeats.iter().map(Vec::as_slice))
        .collect();
    let judged: Vec<f64> = (0..robots.len())
        .map(|i| {
            if moving(i) {
                mean_of(&reference_runs, i)
            } else {
                reference[i]
            }
        })
        .collect();

    let started = Instant::now();
    let results = par_map(robots.len(), threads, |i| {
        run(&robots[i].phenotype, &candidate, &physics)
    });
    let wall = started.elapsed().as_secs_f64();
    let speeds: Vec<f64> = results.iter().map(|r| r.0).collect();
    let cpu: Vec<f64> = results.iter().map(|r| r.1).collect();
    let failed = speeds.iter().filter(|s| !s.is_finite()).count();

    // The candidate again at a step 0.01 % longer: no physical model feels that, so whatever changes is
    // the robots' own sensitivity, which bounds how well one evaluation can rank them against anything.
    let nudged_settings = Settings {
        timestep: candidate.timestep * 1.0001,
        ..candidate.clone()
    };
    let nudged = par_map(robots.len(), threads, |i| {
        run(&robots[i].phenotype, &nudged_settings, &physics).0
    });
    // `--candidate-repeats K` (2): the mean of K candidate evaluations, at steps 0 %, 0.01 %, 0.02 %, ...
    // longer (the second is the nudged run above), which is what averaging evaluations buys a researcher.
    let candidate_repeats: usize = opts.get("candidate-repeats").unwrap_or(2).max(1);
    let more_runs: Vec<Vec<f64>> = (2..candidate_repeats)
        .map(|j| {
            let settings = Settings {
                timestep: candidate.timestep * (1.0 + 1e-4 * j as f64),
                ..candidate.clone()
            };
            par_map(robots.len(), threads, |i| {
                run(&robots[i].phenotype, &settings, &physics).0
            })
        })
        .collect();
    let candidate_runs: Vec<&[f64]> = [&speeds[..], &nudged[..]]
        .into_iter()
        .take(candidate_repeats)
        .chain(more_runs.iter().map(Vec::as_slice))
        .collect();
    let candidate_mean: Vec<f64> = (0..robots.len())
        .map(|i| mean_of(&candidate_runs, i))
        .collect();

    common::export_models(
        opts.get("export-models"),
        robots.iter().map(|r| (r.name.clone(), &r.phenotype)),
        &candidate,
    );
    if let Some(path) = opts.get::<String>("dump") {
        dump(
            &path,
            &robots,
            [&reference, &halved, &speeds, &nudged, &cpu],
            &repeats,
        );
    }

    let (halving, n) = rho(&reference, &halved, moving);
    let halving_errors = relative_changes(&reference, &halved, moving);
    println!(
        "  reference converged? rho(1/{reference_hz} s, 1/{} s) = {halving:.3}, median relative speed change \
         {:.1} %, over {n} moving robots (every {every}th)",
        2.0 * reference_hz,
        100.0 * median(&halving_errors)
    );
    // How well one reference evaluation repeats, and so how reliable the mean of the repeats is.
    let reliability = if let Some(first) = repeats.first() {
        let (r, n) = rho(&reference, first, moving);
        let (r_evolved, _) = rho(&reference, first, |i| robots[i].group.is_evolved());
        let (r_gaits, _) = rho(&reference, first, |i| robots[i].group == Group::Gait);
        let changes = relative_changes(&reference, first, moving);
        let k = repeats.len() + 1;
        let of_mean = spearman_brown(r, k);
        println!(
            "  the reference's own noise: rho(1/{reference_hz} s, a step 0.01 % longer) = {r:.3} over {n} moving \
             robots (evolved {r_evolved:.3}, gaits {r_gaits:.3}), median relative speed change {:.1} %; the \
             candidate is judged against the mean of {k} reference evaluations (reliability {of_mean:.3})",
            100.0 * median(&changes)
        );
        Some((r, of_mean))
    } else {
        None
    };
    let groups: [(&str, Filter); 5] = [
        ("moving sample (gaits + evolved)", Box::new(moving)),
        (
            "evolved fixture (both encodings)",
            Box::new(|i| robots[i].group.is_evolved()),
        ),
        (
            "  evolved tree",
            Box::new(|i| robots[i].group == Group::EvolvedTree),
        ),
        (
            "  evolved L-system",
            Box::new(|i| robots[i].group == Group::EvolvedLSystem),
        ),
        (
            "reference bodies x gaits",
            Box::new(|i| robots[i].group == Group::Gait),
        ),
    ];
    let mut gate = true;
    for (k, (label, keep)) in groups.iter().enumerate() {
        let (r, n) = rho(&speeds, &judged, keep);
        let (rh, nh) = rho(&halved, &reference, keep);
        let gated = k < 2;
        gate &= !gated || r >= GATE_RHO;
        println!(
            "  rho vs reference, {label:34} {r:.3} over {n:3} (reference halved: {rh:.3} over {nh}){}",
            if gated {
                format!(" -> {}", verdict(r >= GATE_RHO))
            } else {
                String::new()
            }
        );
    }
    // The reference against itself at half its step bounds what any candidate can reach.
    let (candidate_moving, _) = rho(&speeds, &judged, moving);
    println!(
        "  rank floor: the candidate's rho over the moving sample is {:.3} below the reference's own halving",
        halving - candidate_moving
    );
    let nudge_changes: Vec<f64> = (0..robots.len())
        .filter(|&i| moving(i) && reference[i] > MOVING && speeds[i].is_finite())
        .map(|i| (nudged[i] - speeds[i]).abs() / speeds[i].abs().max(f64::MIN_POSITIVE))
        .collect();
    let (self_moving, n) = rho(&speeds, &nudged, moving);
    let (self_evolved, _) = rho(&speeds, &nudged, |i| robots[i].group.is_evolved());
    let (self_gaits, _) = rho(&speeds, &nudged, |i| robots[i].group == Group::Gait);
    println!(
        "  one evaluation's own noise: rho(candidate, candidate at a step 0.01 % longer) = {self_moving:.3} over \
         {n} moving robots (evolved {self_evolved:.3}, gaits {self_gaits:.3}), median relative speed change \
         {:.1} %",
        100.0 * median(&nudge_changes)
    );
    // Noise in both runs attenuates a correlation by the square root of their reliabilities (Spearman's
    // correction), so even a candidate that measured exactly what the reference does would show this.
    match reliability {
        None => println!(
            "  so one evaluation can reach rho {:.3} against this reference at best (the square root of its own \
             {self_moving:.3} times the reference's {halving:.3}); the candidate reaches {candidate_moving:.3}",
            (self_moving * halving).sqrt()
        ),
        // With the reference's noise measured the same way as the candidate's, the correction also says
        // how well the two physics agree once neither is measured with noise.
        Some((single, of_mean)) => {
            let (candidate_single, _) = rho(&speeds, &reference, moving);
            println!(
                "  so one evaluation can reach rho {:.3} against the mean reference at best (the square root of \
                 its own {self_moving:.3} times the mean's {of_mean:.3}) and {:.3} against one reference \
                 evaluation; the candidate reaches {candidate_moving:.3} and {candidate_single:.3}",
                (self_moving * of_mean).sqrt(),
                (self_moving * single).sqrt(),
            );
            let runs = Runs {
                candidate: &speeds,
                candidate_nudged: &nudged,
                reference: &reference,
                reference_nudged: &repeats[0],
                judged: &judged,
                evaluations: repeats.len() + 1,
            };
            let evolved = |i: usize| robots[i].group.is_evolved();
            for (label, keep) in [
                ("moving sample", &moving as &dyn Fn(usize) -> bool),
                ("evolved fixture", &evolved),
            ] {
                let which: Vec<usize> = (0..robots.len()).filter(|&i| keep(i)).collect();
                let (lo, hi) = bootstrap(&which, |sample| runs.noise_corrected(sample));
                println!(
                    "  corrected for both noises (Spearman's correction), the candidate's ranks agree with the \
                     reference's to {:.3} over the {label} (95 % bootstrap interval {lo:.3}-{hi:.3})",
                    runs.noise_corrected(&which)
                );
            }
            averaged_candidate(
                &runs,
                &candidate_mean,
                candidate_runs.len(),
                &moving,
                &evolved,
                (self_moving, of_mean),
            );
            // Converged in the sense: halving the step changes the ranks no more than a step 0.01 %
            // longer does, on the same robots.
            let (nudge_checked, n) = rho(&reference, &repeats[0], |i| halved[i].is_finite());
            let nudge_errors = relative_changes(&reference, &repeats[0], |i| halved[i].is_finite());
            println!(
                "  on the {n} robots of the halving check, the reference at a step 0.01 % longer gives rho \
                 {nudge_checked:.3} and a median relative speed change of {:.1} % (its halving: {halving:.3}, \
                 {:.1} %)",
                100.0 * median(&nudge_errors),
                100.0 * median(&halving_errors)
            );
        }
    }
    // The other solve's reference where the cache has it: how much the way the contacts are swept moves
    // the step-to-zero answer, which no step can fix.
    let other = reference_physics(match solve {
        ReferenceSolve::Forward => ReferenceSolve::Symmetric,
        ReferenceSolve::Symmetric => ReferenceSolve::Forward,
    });
    let other_reference: Vec<f64> = robots
        .iter()
        .map(|r| {
            let key = Cache::key(r, reference_hz, &other);
            cache.speeds.get(&key).copied().unwrap_or(f64::NAN)
        })
        .collect();
    let (cross, n) = rho(&reference, &other_reference, moving);
    if n > 0 {
        let (cand, _) = rho(&speeds, &other_reference, moving);
        let (cross_evolved, _) = rho(&reference, &other_reference, |i| {
            robots[i].group.is_evolved()
        });
        let changes = relative_changes(&reference, &other_reference, moving);
        println!(
            "  the other solve's reference ({}): rho against this reference {cross:.3} over {n} moving robots \
             (evolved {cross_evolved:.3}), median relative speed difference {:.1} %; the candidate against it {cand:.3}",
            describe(&other),
            100.0 * median(&changes)
        );
    }
    let (r, n) = rho(&speeds, &judged, |i| robots[i].group == Group::Random);
    println!("  rho vs reference, random generation 0 (apart)      {r:.3} over {n:3}");

    let errors = relative_changes(&judged, &speeds, moving);
    let error = median(&errors);
    gate &= error < GATE_ERROR;
    println!(
        "  median relative speed error over {} robots faster than {MOVING} cm/s: {:.1} % -> {}",
        errors.len(),
        100.0 * error,
        verdict(error < GATE_ERROR)
    );

    let speed_of = |name: &str| speeds[robots.iter().position(|r| r.name == name).unwrap()];
    let (drift, wave) = (speed_of("spider/in-phase"), speed_of("spider/wave"));
    let drift_ok = drift < GATE_DRIFT * wave;
    gate &= drift_ok;
    println!(
        "  symmetric gait: spider in phase drifts {drift:.4} cm/s, its wave walks {wave:.4} cm/s (ratio {:.2}) -> {}",
        drift / wave,
        verdict(drift_ok)
    );

    let mut worst: Vec<usize> = (0..robots.len()).filter(|&i| moving(i)).collect();
    worst.sort_by(|&a, &b| {
        let d = |i: usize| (speeds[i] - judged[i]).abs();
        d(b).total_cmp(&d(a))
    });
    for &i in worst.iter().take(5) {
        println!(
            "  largest difference: {} ({} modules): {:.3} vs reference {:.3} cm/s",
            robots[i].name,
            robots[i].phenotype.body.size(),
            speeds[i],
            judged[i]
        );
    }
    let evolved_costs: Vec<f64> = (0..robots.len())
        .filter(|&i| robots[i].group.is_evolved())
        .map(|i| results[i].1)
        .collect();
    println!(
        "  cost: {failed} failed runs; evolved fixture median {:.3} CPU s per evaluation ({threads} threads, {wall:.0} s wall \
         for the whole sample)",
        median(&evolved_costs)
    );

    let bodies_ok = reference_bodies_stay_down(&candidate, &physics);
    gate &= bodies_ok;
    println!("  fidelity gate: {}", verdict(gate));
}

/// What averaging `k` candidate evaluations (`mean`) gives against the mean reference, beside what Spearman's
/// attenuation predicts from the corrected agreement and the two reliabilities (`self_moving`, one candidate
/// evaluation's; `of_mean`, the mean reference's), and how many evaluations rho >= [`GATE_RHO`] would need.
fn averaged_candidate(
    runs: &Runs,
    mean: &[f64],
    k: usize,
    moving: &dyn Fn(usize) -> bool,
    evolved: &dyn Fn(usize) -> bool,
    (self_moving, of_mean): (f64, f64),
) {
    let which: Vec<usize> = (0..mean.len()).filter(|&i| moving(i)).collect();
    let corrected = runs.noise_corrected(&which);
    let predicted = |k: usize| corrected * (spearman_brown(self_moving, k) * of_mean).sqrt();
    if k >= 2 {
        let (r, _) = rho(mean, runs.judged, moving);
        let (r_evolved, _) = rho(mean, runs.judged, evolved);
        let errors = relative_changes(runs.judged, mean, moving);
        println!(
            "  the mean of {k} candidate evaluations (steps up to {:.2} % longer; {k}x the cost) against the mean \
             reference: rho {r:.3} moving, {r_evolved:.3} evolved, median error {:.1} % (attenuation predicts \
             {:.3} moving) -> would {}",
            1e-2 * (k - 1) as f64,
            100.0 * median(&errors),
            predicted(k),
            verdict(r >= GATE_RHO && r_evolved >= GATE_RHO)
        );
    }
    // The limit of many candidate evaluations is `corrected * sqrt(of_mean)`; below the gate no count does.
    match (1..=16).find(|&k| predicted(k) >= GATE_RHO) {
        Some(needed) => println!(
            "  by attenuation, rho >= {GATE_RHO} over the moving sample needs the mean of {needed} candidate \
             evaluations against this mean reference"
        ),
        None => println!(
            "  by attenuation, no mean of up to 16 candidate evaluations reaches rho >= {GATE_RHO} over the \
             moving sample against this mean reference (the limit is {:.3})",
            corrected * of_mean.sqrt()
        ),
    }
}

/// The reference bodies with the fixed gait at the candidate physics: no failure, all numbers finite, the
/// core's centre between [`SINK_Z`] and [`FLY_OFF_Z`] high, sampled densely.
fn reference_bodies_stay_down(candidate: &Settings, physics: &Physics) -> bool {
    let mut all = true;
    let recorded = Settings {
        record_trajectory: true,
        sample_rate: (1.0 / candidate.timestep).min(100.0),
        ..candidate.clone()
    };
    for name in REFERENCE_BODIES {
        match evaluate_with(&reference(name), &recorded, physics) {
            Ok(e) => {
                let (lo, hi) = core_height_range(&e);
                let finite = e.traits.speed.is_finite()
                    && e.traits.balance.is_finite()
                    && e.trajectory
                        .iter()
                        .all(|p| p.position.iter().chain(&p.rpy).all(|v| v.is_finite()));
                let ok = finite && lo > SINK_Z && hi < FLY_OFF_Z;
                all &= ok;
                println!(
                    "  {name:7} speed {:6.3} cm/s, balance {:.3}, core z in [{lo:.4}, {hi:.4}] m, finite {finite} -> {}",
                    e.traits.speed,
                    e.traits.balance,
                    verdict(ok)
                );
            }
            Err(f) => {
                all = false;
                println!("  {name:7} FAILED: {f}");
            }
        }
    }
    all
}

fn core_height_range(e: &Evaluation) -> (f64, f64) {
    e.trajectory
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.position[2]), hi.max(p.position[2]))
        })
}
