//! Fidelity gate: does the default physics rank and measure moving robots like a converged reference?
//!
//! `cargo bench -p sim --bench fidelity [-- --threads 2 --hz 240 --iters 2 ... --reference-hz 2000
//! --reference-solve forward|symmetric --reference-repeats 2 --candidate-repeats 2 --random 50 --dump FILE
//! --export-models DIR --environment flat|slope|rough|steps --evolved-every K]` (`--dump` writes every
//! robot's speeds as TSV, `--export-models` every robot as an MJCF model and gait for
//! `benches/mujoco/cross_engine.py`)
//!
//! `--environment` runs the whole gate on another ground (`common::environment`: the G×E study's 10° slope
//! and rough ground, or steps), reference included; `--evolved-every K` keeps every K-th robot of each
//! evolved fixture, since a reference on a new ground is computed afresh (about 25 CPU-s per robot).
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
//! motion goes nowhere) drifts less than a tenth of its travelling-wave speed on flat ground (on a slope or
//! rough ground the ground itself moves it, so there the ratio is shown, not gated); and the reference bodies
//! stay on the ground and finite. Reference speeds are kept in `benches/fixtures/fidelity-reference.tsv`
//! (committed) so that candidate physics can be compared without re-running the reference (`--fresh`
//! recomputes it; commit the file again after an engine change).

mod common;

use bench_rows::Table;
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

/// The sample: every gait, every `evolved_every`-th robot of each encoding's evolved fixture, `random`
/// generation-0 robots.
fn sample(random: usize, evolved_every: usize) -> Vec<Robot> {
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
        for (name, phenotype) in evolved(encoding).into_iter().step_by(evolved_every.max(1)) {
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

/// Reference speeds computed earlier, keyed by robot (name and fingerprint), step, engine description and
/// ground (flat ground's keys have none, as before environments existed).
struct Cache {
    path: std::path::PathBuf,
    speeds: HashMap<String, f64>,
    ground: String,
}

impl Cache {
    fn open(fresh: bool, environment: &sim::Environment) -> Cache {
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
        let ground = if environment.is_default() {
            String::new()
        } else {
            format!(", on {environment:?}")
        };
        Cache {
            path,
            speeds,
            ground,
        }
    }

    fn key(&self, robot: &Robot, hz: f64, physics: &Physics) -> String {
        Cache::key_on(&self.ground, robot, hz, physics)
    }

    fn key_on(ground: &str, robot: &Robot, hz: f64, physics: &Physics) -> String {
        format!(
            "{}#{:016x}\t{hz}\t{}{ground}",
            robot.name,
            fingerprint(&robot.phenotype),
            describe(physics),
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
        // Through a temporary file and a rename: a kill mid-write leaves the previous cache whole.
        let partial = self.path.with_extension("tsv.partial");
        let written = std::fs::write(&partial, lines.join("\n") + "\n")
            .and_then(|()| std::fs::rename(&partial, &self.path));
        if let Err(e) = written {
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
    (environment, threads): (&sim::Environment, usize),
    cache: &mut Cache,
) -> Vec<f64> {
    let settings = Settings {
        timestep: 1.0 / hz,
        environment: *environment,
        ..Settings::default()
    };
    let ground = cache.ground.clone();
    let key = |i: usize| Cache::key_on(&ground, &robots[i], hz, physics);
    let missing: Vec<usize> = which
        .iter()
        .copied()
        .filter(|&i| !cache.speeds.contains_key(&key(i)))
        .collect();
    if !missing.is_empty() {
        let started = Instant::now();
        // Saved after every few robots: a reference on another ground takes hours, and a run cut short
        // (a machine's session ending) keeps what it computed.
        for chunk in missing.chunks(2 * threads.max(1)) {
            let speeds = par_map(chunk.len(), threads, |k| {
                run(&robots[chunk[k]].phenotype, &settings, physics).0
            });
            for (&i, s) in chunk.iter().zip(speeds) {
                cache.speeds.insert(key(i), s);
            }
            cache.save();
        }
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

/// The candidate and the reference the gate compares.
struct Setup {
    physics: Physics,
    candidate: Settings,
    threads: usize,
    reference_hz: f64,
    solve: ReferenceSolve,
    reference_engine: Physics,
}

impl Setup {
    fn from_options(opts: &Options) -> Setup {
        let solve: ReferenceSolve = opts
            .get("reference-solve")
            .unwrap_or(ReferenceSolve::Forward);
        Setup {
            physics: opts.physics(),
            candidate: opts.settings(),
            threads: opts.get("threads").unwrap_or(1),
            reference_hz: opts.get("reference-hz").unwrap_or(2000.0),
            solve,
            reference_engine: reference_physics(solve),
        }
    }

    /// "the default" where the candidate is the default physics at the default step, as the docs call it.
    fn candidate_name(&self) -> &'static str {
        let default = describe(&self.physics) == describe(&Physics::default())
            && self.candidate.timestep == Settings::default().timestep;
        if default {
            "the default"
        } else {
            "the candidate"
        }
    }
}

/// The sample's speeds under the reference engine.
struct ReferenceRuns {
    /// Every robot at the reference step.
    reference: Vec<f64>,
    /// At half the step, every `every`-th robot of the moving sample (NaN for the others).
    halved: Vec<f64>,
    every: usize,
    /// The moving sample again at steps 0.01 %, 0.02 %, ... longer.
    repeats: Vec<Vec<f64>>,
    /// What the candidate is judged against: the mean of the reference's evaluations (moving sample).
    judged: Vec<f64>,
}

/// The sample's speeds (and costs) under the candidate.
struct CandidateRuns {
    speeds: Vec<f64>,
    /// CPU seconds per evaluation.
    cpu: Vec<f64>,
    /// Wall seconds of the first pass over the sample.
    wall: f64,
    failed: usize,
    /// At a step 0.01 % longer.
    nudged: Vec<f64>,
    /// The mean of `evaluations` candidate evaluations (the first two being `speeds` and `nudged`).
    mean: Vec<f64>,
    evaluations: usize,
}

fn main() {
    let opts = Options::from_env();
    let setup = Setup::from_options(&opts);
    let mut cache = Cache::open(
        opts.get("fresh").unwrap_or(false),
        &setup.candidate.environment,
    );
    let robots = sample(
        opts.get("random").unwrap_or(50),
        opts.get("evolved-every").unwrap_or(1),
    );
    println!(
        "fidelity: candidate {}, step 1/{:.0} s; reference: {} at 1/{} s, checked at 1/{} s; {} robots, {} s \
         each, on {:?}",
        describe(&setup.physics),
        1.0 / setup.candidate.timestep,
        describe(&setup.reference_engine),
        setup.reference_hz,
        2.0 * setup.reference_hz,
        robots.len(),
        setup.candidate.duration,
        setup.candidate.environment
    );
    let references = reference_runs(&setup, &robots, &opts, &mut cache);
    let candidates = candidate_runs(&setup, &robots, &opts);
    common::export_models(
        opts.get("export-models"),
        robots.iter().map(|r| (r.name.clone(), &r.phenotype)),
        &setup.candidate,
    );
    if let Some(path) = opts.get::<String>("dump") {
        let (r, c) = (&references, &candidates);
        dump(
            &path,
            &robots,
            [&r.reference, &r.halved, &c.speeds, &c.nudged, &c.cpu],
            &r.repeats,
        );
    }

    let ranks_pass = report_ranks(&setup, &robots, &references, &candidates);
    report_other_solve(&setup, &robots, &references, &candidates, &cache);
    let speeds_pass = report_speeds(&setup, &robots, &references, &candidates);
    report_largest_differences(&robots, &references, &candidates);
    report_cost(&setup, &robots, &candidates);
    let bodies = reference_bodies_stay_down(&setup.candidate, &setup.physics);
    println!(
        "  fidelity gate: {}",
        verdict(ranks_pass && speeds_pass && bodies.pass)
    );
    print_rows(&setup, &robots, &references, &candidates, &bodies);
}

/// Whether robot `i` is in the moving sample (every robot but the random generation-0 ones).
fn is_moving(robots: &[Robot], i: usize) -> bool {
    robots[i].group != Group::Random
}

/// The reference over the sample: at its step, at half of it (the convergence check) and at steps 0.01 %,
/// 0.02 %, ... longer (its own noise), from the cache where it has them.
fn reference_runs(
    setup: &Setup,
    robots: &[Robot],
    opts: &Options,
    cache: &mut Cache,
) -> ReferenceRuns {
    let (hz, engine) = (setup.reference_hz, &setup.reference_engine);
    let on = (&setup.candidate.environment, setup.threads);
    let all: Vec<usize> = (0..robots.len()).collect();
    let reference = reference_speeds(robots, &all, (hz, engine), on, cache);
    let moving: Vec<usize> = all
        .iter()
        .copied()
        .filter(|&i| is_moving(robots, i))
        .collect();
    // The halving check runs on every `--halving-every`-th robot of the moving sample (its cost is twice the
    // reference's); the others' entries stay NaN.
    let every: usize = opts.get("halving-every").unwrap_or(7);
    let checked: Vec<usize> = moving.iter().copied().step_by(every.max(1)).collect();
    let halved = reference_speeds(robots, &checked, (2.0 * hz, engine), on, cache);

    // The reference's own noise: the moving sample again at steps 0.01 %, 0.02 %, ... longer (random
    // generation-0 robots repeat exactly, so they are left out); the candidate is judged against the mean.
    let repeat_count: usize = opts.get("reference-repeats").unwrap_or(2);
    let repeats: Vec<Vec<f64>> = (1..repeat_count.max(1))
        .map(|k| {
            let nudged_hz = hz / (1.0 + 1e-4 * k as f64);
            reference_speeds(robots, &moving, (nudged_hz, engine), on, cache)
        })
        .collect();
    let reference_evaluations: Vec<&[f64]> = std::iter::once(&reference[..])
        .chain(repeats.iter().map(Vec::as_slice))
        .collect();
    let judged: Vec<f64> = (0..robots.len())
        .map(|i| {
            if is_moving(robots, i) {
                mean_of(&reference_evaluations, i)
            } else {
                reference[i]
            }
        })
        .collect();
    ReferenceRuns {
        reference,
        halved,
        every,
        repeats,
        judged,
    }
}

/// The candidate over the sample, again at a step 0.01 % longer, and `--candidate-repeats` times in all.
fn candidate_runs(setup: &Setup, robots: &[Robot], opts: &Options) -> CandidateRuns {
    let (candidate, physics, threads) = (&setup.candidate, &setup.physics, setup.threads);
    let started = Instant::now();
    let results = par_map(robots.len(), threads, |i| {
        run(&robots[i].phenotype, candidate, physics)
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
        run(&robots[i].phenotype, &nudged_settings, physics).0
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
                run(&robots[i].phenotype, &settings, physics).0
            })
        })
        .collect();
    let evaluations: Vec<&[f64]> = [&speeds[..], &nudged[..]]
        .into_iter()
        .take(candidate_repeats)
        .chain(more_runs.iter().map(Vec::as_slice))
        .collect();
    let mean: Vec<f64> = (0..robots.len())
        .map(|i| mean_of(&evaluations, i))
        .collect();
    let evaluations = evaluations.len();
    CandidateRuns {
        speeds,
        cpu,
        wall,
        failed,
        nudged,
        mean,
        evaluations,
    }
}

/// The groups of the sample the ranks are reported over: label, column name in the docs, and filter.
fn groups(robots: &[Robot]) -> [(&'static str, &'static str, Filter<'_>); 5] {
    [
        (
            "moving sample (gaits + evolved)",
            "moving",
            Box::new(|i| is_moving(robots, i)),
        ),
        (
            "evolved fixture (both encodings)",
            "evolved",
            Box::new(|i| robots[i].group.is_evolved()),
        ),
        (
            "  evolved tree",
            "tree",
            Box::new(|i| robots[i].group == Group::EvolvedTree),
        ),
        (
            "  evolved L-system",
            "L-system",
            Box::new(|i| robots[i].group == Group::EvolvedLSystem),
        ),
        (
            "reference bodies x gaits",
            "gaits",
            Box::new(|i| robots[i].group == Group::Gait),
        ),
    ]
}

/// The rank figures: the reference's convergence and noise, the candidate's rho per group (gated over the
/// moving sample and the evolved fixture), its own noise, and the agreement corrected for both noises.
/// Whether the ranks pass.
fn report_ranks(
    setup: &Setup,
    robots: &[Robot],
    refs: &ReferenceRuns,
    cands: &CandidateRuns,
) -> bool {
    let moving = |i: usize| is_moving(robots, i);
    let (reference, halved, judged) = (&refs.reference, &refs.halved, &refs.judged);
    let speeds = &cands.speeds;
    let (halving, n) = rho(reference, halved, moving);
    let halving_errors = relative_changes(reference, halved, moving);
    println!(
        "  reference converged? rho(1/{} s, 1/{} s) = {halving:.3}, median relative speed change {:.1} %, \
         over {n} moving robots (every {}th)",
        setup.reference_hz,
        2.0 * setup.reference_hz,
        100.0 * median(&halving_errors),
        refs.every
    );
    let reliability = report_reference_noise(setup, robots, refs);
    let mut pass = true;
    for (k, (label, _, keep)) in groups(robots).iter().enumerate() {
        let (r, n) = rho(speeds, judged, keep);
        let (rh, nh) = rho(halved, reference, keep);
        let gated = k < 2;
        pass &= !gated || r >= GATE_RHO;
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
    let (candidate_moving, _) = rho(speeds, judged, moving);
    println!(
        "  rank floor: the candidate's rho over the moving sample is {:.3} below the reference's own halving",
        halving - candidate_moving
    );
    let self_moving = report_candidate_noise(robots, refs, cands);
    // Noise in both runs attenuates a correlation by the square root of their reliabilities (Spearman's
    // correction), so even a candidate that measured exactly what the reference does would show this.
    match reliability {
        None => println!(
            "  so one evaluation can reach rho {:.3} against this reference at best (the square root of its own \
             {self_moving:.3} times the reference's {halving:.3}); the candidate reaches {candidate_moving:.3}",
            (self_moving * halving).sqrt()
        ),
        Some(reliability) => {
            report_noise_corrected(robots, refs, cands, reliability, self_moving);
            // Converged in the sense: halving the step changes the ranks no more than a step 0.01 %
            // longer does, on the same robots.
            let checked = |i: usize| halved[i].is_finite();
            let (nudge_checked, n) = rho(reference, &refs.repeats[0], checked);
            let nudge_errors = relative_changes(reference, &refs.repeats[0], checked);
            println!(
                "  on the {n} robots of the halving check, the reference at a step 0.01 % longer gives rho \
                 {nudge_checked:.3} and a median relative speed change of {:.1} % (its halving: {halving:.3}, \
                 {:.1} %)",
                100.0 * median(&nudge_errors),
                100.0 * median(&halving_errors)
            );
        }
    }
    pass
}

/// How well one reference evaluation repeats at a step 0.01 % longer, and so how reliable the mean of the
/// repeats is: (one evaluation's reliability, the mean's), if the reference was repeated.
fn report_reference_noise(
    setup: &Setup,
    robots: &[Robot],
    refs: &ReferenceRuns,
) -> Option<(f64, f64)> {
    let first = refs.repeats.first()?;
    let reference = &refs.reference;
    let (r, n) = rho(reference, first, |i| is_moving(robots, i));
    let (r_evolved, _) = rho(reference, first, |i| robots[i].group.is_evolved());
    let (r_gaits, _) = rho(reference, first, |i| robots[i].group == Group::Gait);
    let changes = relative_changes(reference, first, |i| is_moving(robots, i));
    let k = refs.repeats.len() + 1;
    let of_mean = spearman_brown(r, k);
    println!(
        "  the reference's own noise: rho(1/{} s, a step 0.01 % longer) = {r:.3} over {n} moving robots (evolved \
         {r_evolved:.3}, gaits {r_gaits:.3}), median relative speed change {:.1} %; the candidate is judged \
         against the mean of {k} reference evaluations (reliability {of_mean:.3})",
        setup.reference_hz,
        100.0 * median(&changes)
    );
    Some((r, of_mean))
}

/// One candidate evaluation's own noise (rho against itself at a step 0.01 % longer, moving sample),
/// printed with its median speed change.
fn report_candidate_noise(robots: &[Robot], refs: &ReferenceRuns, cands: &CandidateRuns) -> f64 {
    let (speeds, nudged) = (&cands.speeds, &cands.nudged);
    let moving = |i: usize| is_moving(robots, i);
    let nudge_changes: Vec<f64> = (0..robots.len())
        .filter(|&i| moving(i) && refs.reference[i] > MOVING && speeds[i].is_finite())
        .map(|i| (nudged[i] - speeds[i]).abs() / speeds[i].abs().max(f64::MIN_POSITIVE))
        .collect();
    let (self_moving, n) = rho(speeds, nudged, moving);
    let (self_evolved, _) = rho(speeds, nudged, |i| robots[i].group.is_evolved());
    let (self_gaits, _) = rho(speeds, nudged, |i| robots[i].group == Group::Gait);
    println!(
        "  one evaluation's own noise: rho(candidate, candidate at a step 0.01 % longer) = {self_moving:.3} over \
         {n} moving robots (evolved {self_evolved:.3}, gaits {self_gaits:.3}), median relative speed change \
         {:.1} %",
        100.0 * median(&nudge_changes)
    );
    self_moving
}

/// The noise correction's four runs and the mean reference.
fn noise_runs<'a>(refs: &'a ReferenceRuns, cands: &'a CandidateRuns) -> Runs<'a> {
    Runs {
        candidate: &cands.speeds,
        candidate_nudged: &cands.nudged,
        reference: &refs.reference,
        reference_nudged: &refs.repeats[0],
        judged: &refs.judged,
        evaluations: refs.repeats.len() + 1,
    }
}

/// With the reference's noise measured the same way as the candidate's, the correction also says how well
/// the two physics agree once neither is measured with noise; and what averaging candidate runs buys.
fn report_noise_corrected(
    robots: &[Robot],
    refs: &ReferenceRuns,
    cands: &CandidateRuns,
    (single, of_mean): (f64, f64),
    self_moving: f64,
) {
    let moving = |i: usize| is_moving(robots, i);
    let (candidate_moving, _) = rho(&cands.speeds, &refs.judged, moving);
    let (candidate_single, _) = rho(&cands.speeds, &refs.reference, moving);
    println!(
        "  so one evaluation can reach rho {:.3} against the mean reference at best (the square root of its own \
         {self_moving:.3} times the mean's {of_mean:.3}) and {:.3} against one reference evaluation; the \
         candidate reaches {candidate_moving:.3} and {candidate_single:.3}",
        (self_moving * of_mean).sqrt(),
        (self_moving * single).sqrt(),
    );
    let runs = noise_runs(refs, cands);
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
        &cands.mean,
        cands.evaluations,
        &moving,
        &evolved,
        (self_moving, of_mean),
    );
}

/// The other solve's reference where the cache has it: how much the way the contacts are swept moves the
/// step-to-zero answer, which no step can fix.
fn report_other_solve(
    setup: &Setup,
    robots: &[Robot],
    refs: &ReferenceRuns,
    cands: &CandidateRuns,
    cache: &Cache,
) {
    let other = reference_physics(match setup.solve {
        ReferenceSolve::Forward => ReferenceSolve::Symmetric,
        ReferenceSolve::Symmetric => ReferenceSolve::Forward,
    });
    let other_reference: Vec<f64> = robots
        .iter()
        .map(|r| {
            let key = cache.key(r, setup.reference_hz, &other);
            cache.speeds.get(&key).copied().unwrap_or(f64::NAN)
        })
        .collect();
    let moving = |i: usize| is_moving(robots, i);
    let (cross, n) = rho(&refs.reference, &other_reference, moving);
    if n > 0 {
        let (cand, _) = rho(&cands.speeds, &other_reference, moving);
        let (cross_evolved, _) = rho(&refs.reference, &other_reference, |i| {
            robots[i].group.is_evolved()
        });
        let changes = relative_changes(&refs.reference, &other_reference, moving);
        println!(
            "  the other solve's reference ({}): rho against this reference {cross:.3} over {n} moving robots \
             (evolved {cross_evolved:.3}), median relative speed difference {:.1} %; the candidate against it {cand:.3}",
            describe(&other),
            100.0 * median(&changes)
        );
    }
}

/// The random generation-0 robots' ranks (apart), the median speed error and the symmetric drift, the
/// last two gated. Whether both pass.
fn report_speeds(
    setup: &Setup,
    robots: &[Robot],
    refs: &ReferenceRuns,
    cands: &CandidateRuns,
) -> bool {
    let (speeds, judged) = (&cands.speeds, &refs.judged);
    let (r, n) = rho(speeds, judged, |i| robots[i].group == Group::Random);
    println!("  rho vs reference, random generation 0 (apart)      {r:.3} over {n:3}");

    let errors = relative_changes(judged, speeds, |i| is_moving(robots, i));
    let error = median(&errors);
    println!(
        "  median relative speed error over {} robots faster than {MOVING} cm/s: {:.1} % -> {}",
        errors.len(),
        100.0 * error,
        verdict(error < GATE_ERROR)
    );

    let (drift, wave) = symmetric_drift(robots, speeds);
    let held = Drift::of(setup, robots, refs, cands);
    println!(
        "  symmetric gait: spider in phase drifts {drift:.4} cm/s, its wave walks {wave:.4} cm/s (ratio {:.2}, \
         the reference's {:.2}) -> {}",
        held.candidate,
        held.reference,
        if held.on_flat {
            verdict(held.pass()).to_string()
        } else {
            held.target()
        }
    );
    error < GATE_ERROR && held.pass()
}

/// The spider's speed with every joint in phase and under its travelling wave (cm/s), in `speeds`.
fn symmetric_drift(robots: &[Robot], speeds: &[f64]) -> (f64, f64) {
    let speed_of = |name: &str| speeds[robots.iter().position(|r| r.name == name).unwrap()];
    (speed_of("spider/in-phase"), speed_of("spider/wave"))
}

/// The symmetric gait's drift as a share of its wave's speed, the candidate's and the reference's, and
/// whether it is gated.
struct Drift {
    candidate: f64,
    reference: f64,
    on_flat: bool,
}

impl Drift {
    fn of(setup: &Setup, robots: &[Robot], refs: &ReferenceRuns, cands: &CandidateRuns) -> Drift {
        let ratio = |(drift, wave): (f64, f64)| drift / wave;
        Drift {
            candidate: ratio(symmetric_drift(robots, &cands.speeds)),
            reference: ratio(symmetric_drift(robots, &refs.reference)),
            on_flat: setup.candidate.environment.ground == sim::Ground::Flat,
        }
    }

    /// On flat ground a symmetric gait has nowhere to go, so its drift is the engine's own bias. On a slope
    /// gravity pulls it and on rough ground the relief pushes it (and its wave may hardly walk): there its
    /// speed is one more of the moving sample's, judged with them, and the ratio is shown, not gated.
    fn pass(&self) -> bool {
        !self.on_flat || self.candidate < GATE_DRIFT
    }

    fn target(&self) -> String {
        if self.on_flat {
            format!("under {GATE_DRIFT}")
        } else {
            "not gated off flat ground".into()
        }
    }
}

/// The five robots of the moving sample whose speed differs most from the reference's.
fn report_largest_differences(robots: &[Robot], refs: &ReferenceRuns, cands: &CandidateRuns) {
    let (speeds, judged) = (&cands.speeds, &refs.judged);
    let mut worst: Vec<usize> = (0..robots.len())
        .filter(|&i| is_moving(robots, i))
        .collect();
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
}

/// The evolved fixture's median CPU seconds per candidate evaluation.
fn evolved_cost(robots: &[Robot], cands: &CandidateRuns) -> f64 {
    let costs: Vec<f64> = (0..robots.len())
        .filter(|&i| robots[i].group.is_evolved())
        .map(|i| cands.cpu[i])
        .collect();
    median(&costs)
}

fn report_cost(setup: &Setup, robots: &[Robot], cands: &CandidateRuns) {
    println!(
        "  cost: {} failed runs; evolved fixture median {:.3} CPU s per evaluation ({} threads, {:.0} s wall \
         for the whole sample)",
        cands.failed,
        evolved_cost(robots, cands),
        setup.threads,
        cands.wall
    );
}

/// docs/fidelity.md's "Current figures": the ranks per group, then the gate's other figures.
fn print_rows(
    setup: &Setup,
    robots: &[Robot],
    refs: &ReferenceRuns,
    cands: &CandidateRuns,
    bodies: &BodiesDown,
) {
    let ranks = rank_table(setup, robots, refs, cands);
    let gate = gate_figures(setup, robots, refs, cands, bodies);
    let section = if setup.candidate.environment.is_default() {
        "docs/fidelity.md, \"Current figures\"".to_string()
    } else {
        format!(
            "docs/fidelity.md, \"Other grounds\" ({:?})",
            setup.candidate.environment
        )
    };
    bench_rows::print(&section, &[&ranks, &gate]);
}

/// The rank figures per group of the sample.
fn rank_table(
    setup: &Setup,
    robots: &[Robot],
    refs: &ReferenceRuns,
    cands: &CandidateRuns,
) -> Table {
    let groups = groups(robots);
    let the = setup.candidate_name();
    let columns: Vec<String> = groups
        .iter()
        .map(|(_, column, keep)| {
            let n = (0..robots.len()).filter(|&i| keep(i)).count();
            format!("{column} ({n})")
        })
        .collect();
    let mut ranks = Table::new(
        &format!("| figure | {} |", columns.join(" | ")),
        &format!("|---|{}", "---:|".repeat(groups.len())),
    );
    let per_group = |f: &dyn Fn(&Filter) -> String| -> Vec<String> {
        groups.iter().map(|(_, _, keep)| f(keep)).collect()
    };
    let figure = |label: &str, cells: Vec<String>| [vec![label.to_string()], cells].concat();
    if let Some(first) = refs.repeats.first() {
        ranks.row(&figure(
            "the reference against itself at a step 0.01 % longer",
            per_group(&|keep| format!("{:.3}", rho(&refs.reference, first, keep).0)),
        ));
    }
    ranks.row(&figure(
        &format!("{the} against itself at a step 0.01 % longer"),
        per_group(&|keep| format!("{:.3}", rho(&cands.speeds, &cands.nudged, keep).0)),
    ));
    // The gate's two groups in bold, as the gate judges them.
    let gated = |k: usize, cell: String| if k < 2 { format!("**{cell}**") } else { cell };
    let gate_rho: Vec<String> = groups
        .iter()
        .enumerate()
        .map(|(k, (_, _, keep))| {
            gated(
                k,
                format!("{:.3}", rho(&cands.speeds, &refs.judged, keep).0),
            )
        })
        .collect();
    ranks.row(&figure(
        &format!("**{the} against the mean reference (the gate's rho)**"),
        gate_rho,
    ));
    if !refs.repeats.is_empty() {
        let corrected = corrected_cells(robots, refs, cands, &groups);
        ranks.row(&figure(
            "the same, corrected for both noises (95 % interval)",
            corrected,
        ));
    }
    if cands.evaluations >= 2 {
        let cells: Vec<String> = groups
            .iter()
            .enumerate()
            .map(|(k, (_, _, keep))| match k {
                0 | 1 => format!("{:.3}", rho(&cands.mean, &refs.judged, keep).0),
                _ => String::new(),
            })
            .collect();
        ranks.row(&figure(
            &format!(
                "the mean of {} {} evaluations against the mean reference",
                evaluations_word(cands.evaluations),
                the.trim_start_matches("the ")
            ),
            cells,
        ));
    }
    ranks
}

/// The agreement corrected for both noises per group, as the docs report it: with its interval over the two
/// gated groups, without one over each encoding, none over the gaits.
fn corrected_cells(
    robots: &[Robot],
    refs: &ReferenceRuns,
    cands: &CandidateRuns,
    groups: &[(&str, &str, Filter)],
) -> Vec<String> {
    let runs = noise_runs(refs, cands);
    groups
        .iter()
        .enumerate()
        .map(|(k, (_, _, keep))| {
            let which: Vec<usize> = (0..robots.len()).filter(|&i| keep(i)).collect();
            let point = runs.noise_corrected(&which);
            match k {
                0 | 1 => {
                    let (lo, hi) = bootstrap(&which, |s| runs.noise_corrected(s));
                    format!("**{point:.3} ({lo:.3}-{hi:.3})**")
                }
                2 | 3 => format!("{point:.3}"),
                _ => String::new(),
            }
        })
        .collect()
}

/// "two", "three", ... as the docs spell a count of evaluations.
fn evaluations_word(k: usize) -> String {
    match k {
        2 => "two".into(),
        3 => "three".into(),
        4 => "four".into(),
        k => k.to_string(),
    }
}

/// The gate's figures other than ranks, with their targets.
fn gate_figures(
    setup: &Setup,
    robots: &[Robot],
    refs: &ReferenceRuns,
    cands: &CandidateRuns,
    bodies: &BodiesDown,
) -> Table {
    let mut t = Table::new("| figure | measured | target |", "|---|---:|---|");
    let (random, _) = rho(&cands.speeds, &refs.judged, |i| {
        robots[i].group == Group::Random
    });
    t.row(&[
        "rho, random generation-0 robots (reported apart)",
        &format!("{random:.3}"),
        "",
    ]);
    let error = median(&relative_changes(&refs.judged, &cands.speeds, |i| {
        is_moving(robots, i)
    }));
    t.row(&[
        format!("median relative speed error, robots faster than {MOVING} cm/s"),
        format!("**{:.1} %**", 100.0 * error),
        format!(
            "under {:.0} %: {}",
            100.0 * GATE_ERROR,
            pass_word(error < GATE_ERROR)
        ),
    ]);
    let drift = Drift::of(setup, robots, refs, cands);
    t.row(&[
        "symmetric drift: the spider in phase over its wave (the reference's own)".to_string(),
        format!("**{:.2}** ({:.2})", drift.candidate, drift.reference),
        if drift.on_flat {
            format!("{}: {}", drift.target(), pass_word(drift.pass()))
        } else {
            drift.target()
        },
    ]);
    t.row(&[
        "the reference bodies' core height, the fixed gait".to_string(),
        format!("{:.4}-{:.4} m", bodies.lowest, bodies.highest),
        format!(
            "between {SINK_Z} and {FLY_OFF_Z} m, finite: {}",
            pass_word(bodies.pass)
        ),
    ]);
    if let Some(first) = refs.repeats.first() {
        let moving = |i: usize| is_moving(robots, i);
        let (self_moving, _) = rho(&cands.speeds, &cands.nudged, moving);
        let (single, _) = rho(&refs.reference, first, moving);
        let of_mean = spearman_brown(single, refs.repeats.len() + 1);
        t.row(&[
            "the best one evaluation could reach against the mean reference".to_string(),
            format!(
                "{:.3} (sqrt({self_moving:.3} x {of_mean:.3}))",
                (self_moving * of_mean).sqrt()
            ),
            String::new(),
        ]);
    }
    t.row(&[
        format!(
            "evolved fixture, CPU s per evaluation ({} threads)",
            setup.threads
        ),
        format!("{:.3}", evolved_cost(robots, cands)),
        String::new(),
    ]);
    t
}

fn pass_word(ok: bool) -> &'static str {
    if ok { "pass" } else { "fail" }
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

/// How the reference bodies fared at the candidate physics: all passed, and the lowest and highest the core's
/// centre went.
struct BodiesDown {
    pass: bool,
    lowest: f64,
    highest: f64,
}

/// The reference bodies with the fixed gait at the candidate physics: no failure, all numbers finite, the
/// core's centre between [`SINK_Z`] and [`FLY_OFF_Z`] high, sampled densely.
fn reference_bodies_stay_down(candidate: &Settings, physics: &Physics) -> BodiesDown {
    let mut bodies = BodiesDown {
        pass: true,
        lowest: f64::INFINITY,
        highest: f64::NEG_INFINITY,
    };
    let recorded = Settings {
        record_trajectory: true,
        sample_rate: (1.0 / candidate.timestep).min(100.0),
        ..candidate.clone()
    };
    for name in REFERENCE_BODIES {
        match evaluate_with(&reference(name), &recorded, physics) {
            Ok(e) => {
                let (lo, hi) = core_height_range(&e, &sim::Terrain::new(&candidate.environment));
                let finite = e.traits.speed.is_finite()
                    && e.traits.balance.is_finite()
                    && e.trajectory
                        .iter()
                        .all(|p| p.position.iter().chain(&p.rpy).all(|v| v.is_finite()));
                let ok = finite && lo > SINK_Z && hi < FLY_OFF_Z;
                bodies.pass &= ok;
                bodies.lowest = bodies.lowest.min(lo);
                bodies.highest = bodies.highest.max(hi);
                println!(
                    "  {name:7} speed {:6.3} cm/s, balance {:.3}, core z in [{lo:.4}, {hi:.4}] m, finite {finite} -> {}",
                    e.traits.speed,
                    e.traits.balance,
                    verdict(ok)
                );
            }
            Err(f) => {
                bodies.pass = false;
                println!("  {name:7} FAILED: {f}");
            }
        }
    }
    bodies
}

/// The lowest and highest height of the core's centre above the ground under it (on a slope the frame is
/// the slope's, gravity tilted, so the ground's height is that of flat ground).
fn core_height_range(e: &Evaluation, terrain: &sim::Terrain) -> (f64, f64) {
    e.trajectory
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            let z = p.position[2] - terrain.height_at(p.position[0], p.position[1]);
            (lo.min(z), hi.max(z))
        })
}
