//! Step-sensitive robots: can the default physics notice, from inside one evaluation, that a robot's speed
//! depends on the step?
//!
//! `cargo bench -p sim --bench step_sensitivity [-- --threads 2]`
//!
//! Over the fidelity gate's moving sample (the reference bodies under seven gaits and the evolved fixture),
//! each robot's step error is |ln((v + 0.1) / (v_ref + 0.1))| with v its speed at the default step and v_ref
//! the mean of its two reference evaluations (`benches/fixtures/fidelity-reference.tsv`, made by the fidelity
//! bench; 0.1 cm/s keeps robots that hardly move from dominating), and its noise the same measure between the
//! default step and a step 0.01 % longer. A robot is **step-sensitive** when its step error exceeds ln 1.5 (a
//! factor of 1.5 either way) and twice its noise: its speed moves with the step, not with chance. The
//! default run is watched step by step ([`sim::evaluate_observed`]) for what could give it away:
//!
//! - deepest penetration: the largest depth of any contact point (mm);
//! - peak contact force: the largest total normal impulse of one step over the robot's weight times the step;
//! - self-contact: the share of steps with a contact between two parts of the robot;
//! - peak spin: the largest angular speed of any part (rad/s).
//!
//! For each it prints Spearman's rho with the step error and, flagging the 10 % of robots that score highest,
//! how many of the flagged are step-sensitive against the sample's base rate: the rows of
//! docs/cross-engine.md, "Step-sensitive robots: can one evaluation tell?", printed last.

mod common;

use bench_rows::Table;
use common::{
    GAITS, Options, REFERENCE_BODIES, ReferenceSolve, describe, evolved, fingerprint, fixture_path,
    par_map, reference_physics, spearman, with_gait,
};
use robot::brain::Phenotype;
use sim::{Physics, Settings, World, evaluate_observed, evaluate_with};
use std::collections::HashMap;

/// Step error above which (and above twice the noise) a robot counts as step-sensitive: a factor of 1.5.
const SENSITIVE: f64 = 0.405_465;
/// Added to speeds (cm/s) before taking ratios.
const FLOOR: f64 = 0.1;
/// Share of the sample a diagnostic flags.
const FLAGGED: f64 = 0.1;

/// What one watched evaluation showed.
#[derive(Debug, Clone, Copy, Default)]
struct Signs {
    penetration_mm: f64,
    peak_force: f64,
    self_contact: f64,
    peak_spin: f64,
}

/// A sign's name and how to read it off a run.
type Sign = (&'static str, fn(&Signs) -> f64);

const SIGNS: [Sign; 4] = [
    ("deepest penetration of any contact (mm)", |s| {
        s.penetration_mm
    }),
    (
        "peak total contact impulse of a step / (weight × step)",
        |s| s.peak_force,
    ),
    ("share of steps with a self-contact", |s| s.self_contact),
    ("peak angular speed of any part (rad/s)", |s| s.peak_spin),
];

/// The default run of `p`, watched: its speed and signs.
fn watched(p: &Phenotype, settings: &Settings, physics: &Physics) -> (f64, Signs) {
    let mut signs = Signs::default();
    let mut steps = 0u64;
    let mut self_steps = 0u64;
    let mut weight = None;
    let mut observe = |_t: f64, w: &World| {
        let world = &w.physics;
        let mass: f64 = *weight.get_or_insert_with(|| {
            w.parts
                .iter()
                .map(|&h| f64::from(world.bodies[h].mass()))
                .sum::<f64>()
                * 9.81
                * settings.timestep
        });
        let robot = |c: rapier3d::prelude::ColliderHandle| {
            world.colliders[c]
                .parent()
                .is_some_and(|b| w.parts.contains(&b))
        };
        let (mut impulse, mut touching_itself) = (0.0f64, false);
        for pair in world.contact_pairs() {
            let own = robot(pair.collider1) && robot(pair.collider2);
            for m in pair.manifolds() {
                for point in &m.points {
                    signs.penetration_mm =
                        signs.penetration_mm.max(-1000.0 * f64::from(point.dist));
                    impulse += f64::from(point.data.impulse).abs();
                    touching_itself |= own && point.dist <= 0.0;
                }
            }
        }
        signs.peak_force = signs.peak_force.max(impulse / mass);
        for &h in &w.parts {
            let spin = f64::from(world.bodies[h].angvel().length());
            signs.peak_spin = signs.peak_spin.max(spin);
        }
        steps += 1;
        self_steps += u64::from(touching_itself);
    };
    let speed =
        evaluate_observed(p, settings, physics, &mut observe).map_or(f64::NAN, |e| e.traits.speed);
    signs.self_contact = self_steps as f64 / steps.max(1) as f64;
    (speed, signs)
}

/// The moving sample, named as the fidelity bench names it.
fn sample() -> Vec<(String, Phenotype)> {
    let mut v = Vec::new();
    for body in REFERENCE_BODIES {
        for gait in &GAITS {
            v.push((format!("{body}/{}", gait.name), with_gait(body, gait)));
        }
    }
    for encoding in ["tree", "lsystem"] {
        v.extend(evolved(encoding));
    }
    v
}

/// The mean reference speed of every robot the fidelity bench's cache holds (NaN for the others).
fn reference_means(robots: &[(String, Phenotype)]) -> Vec<f64> {
    let path = fixture_path("fidelity-reference.tsv");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let speeds: HashMap<&str, f64> = text
        .lines()
        .filter_map(|l| {
            let (k, v) = l.rsplit_once('\t')?;
            Some((k, v.parse().ok()?))
        })
        .collect();
    let engine = describe(&reference_physics(ReferenceSolve::Forward));
    robots
        .iter()
        .map(|(name, p)| {
            let key = |hz: f64| format!("{name}#{:016x}\t{hz}\t{engine}", fingerprint(p));
            let runs = [2000.0, 2000.0 / 1.0001].map(|hz| speeds.get(key(hz).as_str()).copied());
            match runs {
                [Some(a), Some(b)] => (a + b) / 2.0,
                _ => f64::NAN,
            }
        })
        .collect()
}

fn log_ratio(a: f64, b: f64) -> f64 {
    ((a + FLOOR) / (b + FLOOR)).ln().abs()
}

fn main() {
    let opts = Options::from_env();
    let physics = opts.physics();
    let settings = opts.settings();
    let threads: usize = opts.get("threads").unwrap_or(1);
    let robots = sample();
    let reference = reference_means(&robots);
    let runs = par_map(robots.len(), threads, |i| {
        watched(&robots[i].1, &settings, &physics)
    });
    let nudged_settings = Settings {
        timestep: settings.timestep * 1.0001,
        ..settings.clone()
    };
    let nudged = par_map(robots.len(), threads, |i| {
        evaluate_with(&robots[i].1, &nudged_settings, &physics).map_or(f64::NAN, |e| e.traits.speed)
    });
    let kept: Vec<usize> = (0..robots.len())
        .filter(|&i| reference[i].is_finite() && runs[i].0.is_finite() && nudged[i].is_finite())
        .collect();
    let error: Vec<f64> = kept
        .iter()
        .map(|&i| log_ratio(runs[i].0, reference[i]))
        .collect();
    let noise: Vec<f64> = kept
        .iter()
        .map(|&i| log_ratio(runs[i].0, nudged[i]))
        .collect();
    let sensitive: Vec<bool> = error
        .iter()
        .zip(&noise)
        .map(|(&e, &n)| e > SENSITIVE && e > 2.0 * n)
        .collect();
    let base = sensitive.iter().filter(|&&s| s).count();
    println!(
        "step sensitivity: {} of {} moving robots with a reference ({} s each, step 1/{:.0} s, {}); {base} \
         step-sensitive (step error > ln 1.5 and > twice the noise of a step 0.01 % longer), base rate {:.1} %",
        kept.len(),
        robots.len(),
        settings.duration,
        1.0 / settings.timestep,
        describe(&physics),
        100.0 * base as f64 / kept.len().max(1) as f64
    );
    let flagged = ((kept.len() as f64 * FLAGGED).round() as usize).max(1);
    let mut table = Table::new(
        &format!(
            "| sign | ρ with the step error | ρ with the step-0.01 % noise | step-sensitive in its top {flagged} |"
        ),
        "|---|---:|---:|---:|",
    );
    for (name, sign) in SIGNS {
        let values: Vec<f64> = kept.iter().map(|&i| sign(&runs[i].1)).collect();
        let mut order: Vec<usize> = (0..kept.len()).collect();
        order.sort_by(|&a, &b| values[b].total_cmp(&values[a]));
        let hits = order[..flagged].iter().filter(|&&k| sensitive[k]).count();
        table.row(&[
            name.to_string(),
            format!("{:.3}", spearman(&values, &error)),
            format!("{:.3}", spearman(&values, &noise)),
            format!("{hits} ({:.0} %)", 100.0 * hits as f64 / flagged as f64),
        ]);
    }
    println!(
        "\nstep-sensitive robots (speed at the default step, a step 0.01 % longer, the reference; signs):"
    );
    for (k, &i) in kept.iter().enumerate().filter(|(k, _)| sensitive[*k]) {
        let s = runs[i].1;
        println!(
            "  {}: {:.2} / {:.2} / {:.2} cm/s; penetration {:.1} mm, force {:.0}x, self-contact {:.0} %, spin {:.0} rad/s (error {:.2}, noise {:.2})",
            robots[i].0,
            runs[i].0,
            nudged[i],
            reference[i],
            s.penetration_mm,
            s.peak_force,
            100.0 * s.self_contact,
            s.peak_spin,
            error[k],
            noise[k]
        );
    }
    bench_rows::print(
        "docs/cross-engine.md, \"Step-sensitive robots: can one evaluation tell?\"",
        &[&table],
    );
}
