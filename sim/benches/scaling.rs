//! Scaling: seconds per 30-s evaluation of evolved bodies by size, one core, at the default physics.
//!
//! `cargo bench -p sim --bench scaling [-- --runs 3 --hz 240 ...engine options]`
//!
//! Four evolved bodies of each size (5, 10, 20, 30, 40 and 50 modules, from the paper-setup runs of both
//! encodings, `benches/fixtures/evolved-by-size.jsonl`), each driven by its own genes, evaluated `--runs`
//! times; the median CPU time of this thread per body, then the median over the bodies of a size. Beside
//! it, Revolve2 1.2.4 on MuJoCo (its 1-ms RK4 step, 20-Hz control, random CPG brain) on the same bodies
//! (`fixtures/revolve2-by-size.tsv`, from `benches/revolve2/revolve2_timing.py` on the bodies this bench's
//! `--export-bodies` writes), the median over the bodies of a size, measured on one core of the host named
//! in the header: the ratio only holds on that host.
//!
//! `--export-bodies DIR [--export-evolved tree|lsystem]` writes each body (of the fidelity gate's evolved
//! fixture of that encoding, if given) as a body file (`bodies/*.json`'s format, `DIR/<name>.json`, with
//! its size and joint count in `DIR/index.tsv`) instead of timing, so that another simulator can be timed
//! on the very same bodies (`docs/performance-simulation.md`, "Against Revolve2 on the same bodies").
//!
//! The output ends with the rows of docs/performance-simulation.md, "Cost by body size (scaling)".
//!
//! `--environments N` also times the bodies of N modules on a slope, rough ground and steps beside flat
//! ground (the rows of docs/performance-simulation.md, "Cost by environment").
//!
//! `--size N` runs only the bodies of N modules. `--digest true` also prints a hash of every evaluation's traits (their exact bits), so that an engine
//! change meant to change no result can be checked against the build before it.

mod common;

use bench_rows::Table;
use common::{ENVIRONMENTS, Options, cpu_timed, describe, fixture, median};
use sim::evaluate_with;
use std::hash::{DefaultHasher, Hash, Hasher};

/// Revolve2 1.2.4's CPU seconds per 30-s evaluation of each fixture body, by name
/// (`fixtures/revolve2-by-size.tsv`, written by `benches/revolve2/revolve2_timing.py`).
fn revolve2_times() -> std::collections::HashMap<String, f64> {
    let path = format!(
        "{}/benches/fixtures/revolve2-by-size.tsv",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split('\t').collect();
    let column = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("{path}: no {name} column"))
    };
    let (name, cpu) = (column("name"), column("cpu_s"));
    lines
        .map(|line| {
            let fields: Vec<&str> = line.split('\t').collect();
            let seconds = fields[cpu]
                .parse()
                .unwrap_or_else(|e| panic!("{path}: {line}: {e}"));
            (fields[name].to_string(), seconds)
        })
        .collect()
}

fn main() {
    let opts = Options::from_env();
    let physics = opts.physics();
    let settings = opts.settings();
    let runs: usize = opts.get("runs").unwrap_or(3);
    let digest_wanted: bool = opts.get("digest").unwrap_or(false);
    // DefaultHasher::new() has fixed keys, so the digest is the same in every process of one toolchain.
    let mut digest = DefaultHasher::new();
    println!(
        "scaling: {}, step 1/{:.0} s, {} s per evaluation, median of {runs} runs per body, one thread",
        describe(&physics),
        1.0 / settings.timestep,
        settings.duration
    );
    if let Some(dir) = opts.get::<String>("export-bodies") {
        // `--export-evolved tree|lsystem` exports the fidelity gate's evolved fixture of that encoding
        // instead, so that another simulator can be checked on the same bodies.
        let robots = match opts.get::<String>("export-evolved") {
            Some(encoding) => common::evolved(&encoding),
            None => fixture("evolved-by-size.jsonl", "evolved"),
        };
        export_bodies(&robots, std::path::Path::new(&dir));
        return;
    }
    let robots = fixture("evolved-by-size.jsonl", "evolved");
    let mut sizes: Vec<usize> = robots.iter().map(|(_, p)| p.body.size()).collect();
    sizes.sort_unstable();
    sizes.dedup();
    if let Some(only) = opts.get::<usize>("size") {
        sizes.retain(|&s| s == only);
    }
    let revolve2 = revolve2_times();
    println!(
        "  (Revolve2: the same bodies on MuJoCo, its standard 1-ms RK4 step, 20-Hz control, random CPG brain,\n   \
         measured 2026-12-16 on one core of an \"Intel Xeon Processor @ 2.00GHz\" host; the ratio holds on that host)"
    );
    println!("  modules  joints  s per evaluation (bodies)         Revolve2  ratio");
    let mut table = Table::new(
        &format!(
            "| modules | mean joints | CPU s per {}-s evaluation |",
            settings.duration
        ),
        "|---:|---:|---:|",
    );
    for size in sizes {
        let bodies: Vec<_> = robots
            .iter()
            .filter(|(_, p)| p.body.size() == size)
            .collect();
        let mut per_body = Vec::new();
        for (name, p) in &bodies {
            let mut times = Vec::new();
            for _ in 0..runs {
                let (r, t) = cpu_timed(|| evaluate_with(p, &settings, &physics));
                match r {
                    // Debug prints each f64 in its shortest round-trip form, so equal text is equal bits.
                    Ok(e) => format!("{:?}", e.traits).hash(&mut digest),
                    Err(e) => println!("    ({name} failed: {e})"),
                }
                times.push(t);
            }
            per_body.push(median(&times));
        }
        let joints = bodies
            .iter()
            .map(|(_, p)| p.body.joint_count())
            .sum::<usize>() as f64
            / bodies.len() as f64;
        let m = median(&per_body);
        let list: Vec<String> = per_body.iter().map(|t| format!("{t:.3}")).collect();
        let theirs: Vec<f64> = bodies
            .iter()
            .filter_map(|(name, _)| revolve2.get(name.as_str()).copied())
            .collect();
        let (rev, ratio) = if theirs.len() == bodies.len() {
            let r = median(&theirs);
            (format!("{r:6.2} s"), format!("{:5.1}x", r / m))
        } else {
            ("      -".into(), "    -".into())
        };
        println!(
            "  {size:7}  {joints:6.1}  {m:.3} ({:24})  {rev}  {ratio}",
            list.join(" ")
        );
        table.row(&[size.to_string(), format!("{joints:.1}"), format!("{m:.3}")]);
    }
    if digest_wanted {
        println!("digest of every result: {:016x}", digest.finish());
    }
    bench_rows::print(
        "docs/performance-simulation.md, \"Cost by body size (scaling)\"",
        &[&table],
    );
    if let Some(size) = opts.get::<usize>("environments") {
        let bodies: Vec<_> = robots
            .iter()
            .filter(|(_, p)| p.body.size() == size)
            .collect();
        let table = by_environment(&bodies, &settings, &physics, runs);
        bench_rows::print(
            "docs/performance-simulation.md, \"Cost by environment\"",
            &[&table],
        );
    }
}

/// `--environments N`: the median CPU seconds per evaluation of the bodies of N modules in each environment
/// (the median of `runs` per body, then over the bodies), beside flat ground's.
fn by_environment(
    bodies: &[&(String, robot::brain::Phenotype)],
    settings: &sim::Settings,
    physics: &sim::Physics,
    runs: usize,
) -> Table {
    let mut table = Table::new(
        &format!(
            "| ground | CPU s per {}-s evaluation | vs flat |",
            settings.duration
        ),
        "|---|---:|---:|",
    );
    let mut flat = None;
    for (label, environment) in ENVIRONMENTS.map(common::environment) {
        let settings = sim::Settings {
            environment,
            ..settings.clone()
        };
        let per_body: Vec<f64> = bodies
            .iter()
            .map(|(name, p)| {
                let times: Vec<f64> = (0..runs)
                    .map(|_| {
                        let (r, t) = cpu_timed(|| evaluate_with(p, &settings, physics));
                        if let Err(e) = r {
                            println!("    ({name} failed on {label}: {e})");
                        }
                        t
                    })
                    .collect();
                median(&times)
            })
            .collect();
        let m = median(&per_body);
        let base = *flat.get_or_insert(m);
        println!("  {label:32} {m:.3} s ({:.2}x flat)", m / base);
        table.row(&[
            label.to_string(),
            format!("{m:.3}"),
            format!("{:.2}", m / base),
        ]);
    }
    table
}

/// Writes every robot's body as a body file in `dir`, and `dir/index.tsv` (name, modules, joints). A robot
/// driven by one oscillator per joint keeps its genes: each joint's node carries its `oscillator` (period
/// s, phase as a fraction of the period, amplitude as a share of the joint's range), so that another
/// simulator can drive the body as heredity does.
fn export_bodies(robots: &[(String, robot::brain::Phenotype)], dir: &std::path::Path) {
    std::fs::create_dir_all(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    let mut index = String::from("name\tmodules\tjoints\n");
    for (name, p) in robots {
        let modules = p.body.modules();
        let mut oscillators = vec![None; modules.len()];
        if let robot::Brain::Oscillators(genes) = &p.brain {
            for (joint, module) in p.body.joint_indices().enumerate() {
                oscillators[module] = genes.get(joint).copied();
            }
        }
        let tree = subtree(modules, &oscillators, 0);
        let value = robot::body::write_tree(&tree, &mut |node, map| {
            if let Some(o) = node.payload {
                map.insert(
                    "oscillator".into(),
                    serde_json::json!({"period": o.period, "phase": o.phase, "amplitude": o.amplitude}),
                );
            }
        });
        let text = serde_json::to_string_pretty(&value).expect("a body tree serialises");
        let path = dir.join(format!("{name}.json"));
        std::fs::write(&path, text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        index += &format!("{name}\t{}\t{}\n", p.body.size(), p.body.joint_count());
    }
    let path = dir.join("index.tsv");
    std::fs::write(&path, index).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    println!("wrote {} body files to {}", robots.len(), dir.display());
}

/// The tree below module `at` of a placed body, each module carrying its oscillator (joints driven by one).
fn subtree(
    modules: &[robot::body::PlacedModule],
    oscillators: &[Option<robot::brain::Oscillator>],
    at: usize,
) -> robot::Node<Option<robot::brain::Oscillator>> {
    let mut node = robot::Node::new(modules[at].kind, modules[at].rotation, oscillators[at]);
    for (i, m) in modules.iter().enumerate() {
        if let Some((parent, slot)) = m.parent
            && parent == at
        {
            node.set_child(slot, subtree(modules, oscillators, i));
        }
    }
    node
}
