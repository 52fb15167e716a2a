//! Speed of robots at several physics steps: `cargo run --release -p sim --example converge -- --steps 60,240,1000
//! [--threads 2] [engine options as in the benches] FILE...` (body files get the reference gait; genome files
//! their own brain). Prints `file,hz,speed_cm_s,cpu_s` lines.

#[path = "../benches/common/mod.rs"]
mod common;

use common::{Options, par_map};
use robot::brain::{Brain, Phenotype, reference_gait};
use robot::{Body, DecodeSettings, Genotype};

fn load(path: &str) -> Phenotype {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    if let Ok(g) = Genotype::from_json(&text) {
        return g.decode(&DecodeSettings::default()).expect("decodes");
    }
    let body = Body::build(&robot::body::from_json(&text).expect("body file")).expect("body");
    let joints = body.joint_count();
    Phenotype {
        body,
        brain: Brain::Oscillators(reference_gait(joints)),
    }
}

fn main() {
    let opts = Options::from_env();
    let physics = opts.physics();
    let hz: String = opts.get("steps").unwrap_or_else(|| "60".into());
    let hz: Vec<f64> = hz.split(',').map(|h| h.parse().unwrap()).collect();
    let threads: usize = opts.get("threads").unwrap_or(1);
    let files: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a.ends_with(".json"))
        .collect();
    let jobs: Vec<(usize, f64)> = (0..files.len())
        .flat_map(|f| hz.iter().map(move |&h| (f, h)))
        .collect();
    let base = opts.settings();
    par_map(jobs.len(), threads, |i| {
        let (f, h) = jobs[i];
        let p = load(&files[f]);
        let settings = sim::Settings {
            timestep: 1.0 / h,
            ..base.clone()
        };
        let t = std::time::Instant::now();
        let r = sim::evaluate_with(&p, &settings, &physics);
        let speed = r
            .map(|e| format!("{:.4}", e.traits.speed))
            .unwrap_or_else(|e| format!("FAIL {e}"));
        println!(
            "{},{h},{speed},{:.2}",
            files[f].rsplit('/').next().unwrap(),
            t.elapsed().as_secs_f64()
        );
    });
}
