//! What the worker's bounds on one request cost, measured in-process: decoding a genome whose CPPN is at the
//! message's limits, at several module limits and neighbour distances, against its bound on decode work; and
//! simulating the spider at several step counts, against the bound on simulated steps x modules.
//!
//! `cargo run --release -p worker --example request_bounds`

use robot::brain::reference_gait;
use robot::cppn::{Activation, CppnGenome, HiddenNode, Link};
use robot::{Body, DecodeSettings, Genotype, TreeGenome};
use std::time::Instant;

/// A valid CPPN of 1000 hidden nodes in a chain (each also fed by an input and feeding the output).
fn big_cppn() -> CppnGenome {
    let hidden = (0..1000)
        .map(|k| HiddenNode {
            id: 10 + k,
            activation: Activation::ALL[0],
        })
        .collect();
    let mut links = Vec::new();
    for k in 0..1000u64 {
        let mut push = |from, to| {
            let innovation = links.len() as u64 + 100;
            links.push(Link {
                innovation,
                from,
                to,
                weight: 0.5,
            });
        };
        push(k % 8, 10 + k);
        push(10 + k, 9);
        if k > 0 {
            push(9 + k, 10 + k);
        }
    }
    CppnGenome::new(hidden, links).expect("a valid CPPN")
}

/// A straight chain from the core's front: joint, brick, joint, brick... `modules` modules in all.
fn chain(modules: usize) -> String {
    let kind = |k: usize| if k % 2 == 1 { "joint" } else { "brick" };
    let last = modules - 1;
    let mut json = format!("{{\"module\":\"{}\",\"rotation\":0}}", kind(last));
    for k in (1..last).rev() {
        json = format!(
            "{{\"module\":\"{}\",\"rotation\":0,\"children\":{{\"front\":{json}}}}}",
            kind(k)
        );
    }
    format!("{{\"module\":\"core\",\"children\":{{\"front\":{json}}}}}")
}

fn main() {
    println!(
        "bounds: decode work {} units, simulation {} steps x modules",
        worker_bounds().0,
        worker_bounds().1
    );
    // Hybrid genomes whose body is a straight chain of joints and bricks as long as the module limit: every
    // other module is a joint, so the CPPN is queried for as many joints and couplings as a body can have.
    let cppn = big_cppn();
    println!(
        "\ndecode (hybrid chain body as long as max_modules, CPPN of {} nodes and {} links):",
        cppn.hidden().len(),
        cppn.links().len()
    );
    println!(
        "{:>12} {:>10} {:>14} {:>10} {:>14}",
        "max_modules", "distance", "bound (units)", "seconds", "ns per unit"
    );
    for (max_modules, distance) in [(20, 2), (50, 2), (50, 100)] {
        let body = robot::body::from_json(&chain(max_modules)).expect("a chain body");
        let g = Genotype::Hybrid(robot::HybridGenome {
            body: body.clone(),
            cppn: cppn.clone(),
        });
        let settings = DecodeSettings {
            max_modules,
            neighbour_distance: distance,
            ..DecodeSettings::default()
        };
        let bound = g.decode_work(&settings);
        let t = Instant::now();
        let p = g.decode(&settings).expect("decodes");
        let s = t.elapsed().as_secs_f64();
        std::hint::black_box(p);
        println!(
            "{max_modules:>12} {distance:>10} {bound:>14} {s:>10.4} {:>14.3}",
            s * 1e9 / bound as f64
        );
    }

    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../bodies/spider.json");
    let body =
        robot::body::from_json(&std::fs::read_to_string(path).expect("spider")).expect("body");
    let joints = Body::build(&body).expect("spider").joint_count();
    let genome = TreeGenome::from_body(&body, &reference_gait(joints)).expect("genome");
    let phenotype = Genotype::Tree(genome)
        .decode(&DecodeSettings::default())
        .expect("decodes");
    println!(
        "\nsimulation (spider, {} modules, max_modules 10 in the bound):",
        phenotype.body.size()
    );
    println!(
        "{:>10} {:>10} {:>14} {:>10} {:>14}",
        "duration", "timestep", "bound", "seconds", "us per unit"
    );
    for (duration, timestep) in [
        (30.0, 1.0 / 120.0),
        (30.0, 1.0 / 2000.0),
        (100.0, 1.0 / 4000.0),
    ] {
        let settings = sim::Settings {
            duration,
            timestep,
            ..sim::Settings::default()
        };
        let bound = (duration / timestep).ceil() as u64 * 10;
        let t = Instant::now();
        let e = sim::evaluate(&phenotype, &settings);
        let s = t.elapsed().as_secs_f64();
        std::hint::black_box(e.ok());
        println!(
            "{duration:>10} {timestep:>10.6} {bound:>14} {s:>10.3} {:>14.3}",
            s * 1e6 / bound as f64
        );
    }
}

fn worker_bounds() -> (u64, u64) {
    (worker::MAX_DECODE_WORK, worker::MAX_SIM_WORK)
}
