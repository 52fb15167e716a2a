//! One evaluation, from request to response: check and decode (cheap, may reject), then simulate
//! (expensive, on a blocking thread). Pure apart from measuring its own wall time.

use crate::limits::{MAX_DECODE_WORK, MAX_SIM_WORK};
use proto::convert::{self, ConvertError, EvaluateJob};
use proto::v1;
use robot::{DecodeError, Phenotype};
use sim::{Evaluation, Settings, SimFailure};
use std::time::Instant;

/// A request the worker refuses: `INVALID_ARGUMENT`, with this message.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Rejection {
    /// The message does not describe a valid genotype and settings.
    #[error("{0}")]
    Invalid(#[from] ConvertError),
    /// The genotype is well-formed but does not decode into a robot.
    #[error("genotype does not decode: {0}")]
    Decode(#[from] DecodeError),
    /// The request asks for more work than one evaluation may take.
    #[error("the request asks for {asked} {what}, more than the {limit} one evaluation may take")]
    TooMuchWork {
        /// What is counted.
        what: &'static str,
        /// What the request asks for.
        asked: u64,
        /// The bound.
        limit: u64,
    },
}

/// A request whose message is valid and whose cost is within bounds, not decoded yet.
#[derive(Debug, Clone)]
pub struct Checked {
    job: EvaluateJob,
}

impl Checked {
    /// The individual, echoed in the response.
    pub fn individual_id(&self) -> u64 {
        self.job.individual_id
    }
}

/// Converts a request and bounds its cost, without decoding: cheap (linear in the message, which the
/// message size limit bounds), so it runs before a simulation slot is taken.
pub fn check(req: &v1::EvaluateRequest) -> Result<Checked, Rejection> {
    let job: EvaluateJob = convert::job_from_proto(req)?;
    let decode = job.genotype.decode_work(&job.decode);
    if decode > MAX_DECODE_WORK {
        return Err(Rejection::TooMuchWork {
            what: "units of decode work (modules x CPG couplings x CPPN size)",
            asked: decode,
            limit: MAX_DECODE_WORK,
        });
    }
    let steps = (job.settings.duration / job.settings.timestep).ceil() as u64;
    let sim = steps.saturating_mul(job.decode.max_modules as u64);
    if sim > MAX_SIM_WORK {
        return Err(Rejection::TooMuchWork {
            what: "simulated steps x modules (duration / timestep x max_modules)",
            asked: sim,
            limit: MAX_SIM_WORK,
        });
    }
    Ok(Checked { job })
}

/// Decodes a checked request: the expensive part before simulating, so it runs on a blocking thread.
pub fn decode(c: Checked) -> Result<Prepared, Rejection> {
    let job = c.job;
    let phenotype = job.genotype.decode(&job.decode)?;
    Ok(Prepared {
        individual_id: job.individual_id,
        seed: job.seed,
        phenotype,
        settings: job.settings,
    })
}

/// A checked, decoded request, ready to simulate.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// The individual, echoed in the response.
    pub individual_id: u64,
    /// The individual's seed (the simulation is deterministic and draws nothing from it today).
    pub seed: u64,
    /// The robot.
    pub phenotype: Phenotype,
    /// How to simulate it.
    pub settings: Settings,
}

/// Checks and decodes a request.
#[cfg(test)]
pub fn prepare(req: &v1::EvaluateRequest) -> Result<Prepared, Rejection> {
    decode(check(req)?)
}

/// Simulates a robot and measures how long it took (s).
pub fn run(phenotype: &Phenotype, settings: &Settings) -> (Result<Evaluation, SimFailure>, f64) {
    let start = Instant::now();
    let result = sim::evaluate(phenotype, settings);
    (result, start.elapsed().as_secs_f64())
}

/// Simulates a prepared request; a blown-up simulation is a FAILED response, not an error. `stop` is checked
/// between physics steps: once it says so the run ends, and the caller gets `None`.
pub fn simulate(p: &Prepared, stop: &dyn Fn() -> bool) -> Option<v1::EvaluateResponse> {
    let start = Instant::now();
    let result = sim::evaluate_until(&p.phenotype, &p.settings, stop);
    let wall = start.elapsed().as_secs_f64();
    if let Err(SimFailure::Stopped { t }) = result {
        tracing::info!(
            id = p.individual_id,
            t,
            "evaluation stopped: nobody waits for it"
        );
        return None;
    }
    match &result {
        Ok(e) => tracing::debug!(
            id = p.individual_id,
            seed = p.seed,
            size = e.traits.morphology.size,
            joints = e.traits.morphology.joints,
            speed = e.traits.speed,
            balance = e.traits.balance,
            wall_s = wall,
            "evaluated"
        ),
        Err(f) => tracing::warn!(
            id = p.individual_id,
            seed = p.seed,
            wall_s = wall,
            "simulation failed: {f}"
        ),
    }
    Some(convert::evaluate_response(p.individual_id, &result, wall))
}

/// The whole evaluation of one request, in the calling thread.
#[cfg(test)]
pub fn evaluate(req: &v1::EvaluateRequest) -> Result<v1::EvaluateResponse, Rejection> {
    Ok(simulate(&prepare(req)?, &|| false).expect("never stopped"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use robot::brain::reference_gait;
    use robot::{Body, Genotype, TreeGenome};

    fn spider() -> robot::BodyTree {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../bodies/spider.json"
        ))
        .unwrap();
        robot::body::from_json(&text).unwrap()
    }

    fn request(settings: Settings) -> v1::EvaluateRequest {
        let body = spider();
        let joints = Body::build(&body).unwrap().joint_count();
        let genome = TreeGenome::from_body(&body, &reference_gait(joints)).unwrap();
        convert::evaluate_request(&EvaluateJob {
            individual_id: 17,
            seed: 7,
            genotype: Genotype::Tree(genome),
            decode: robot::DecodeSettings::default(),
            settings,
        })
    }

    fn short() -> Settings {
        Settings {
            duration: 2.0,
            ..Settings::default()
        }
    }

    #[test]
    fn a_request_gives_the_traits_of_the_in_process_simulation() {
        let req = request(short());
        let resp = evaluate(&req).unwrap();
        assert_eq!(resp.individual_id, 17);
        assert_eq!(resp.status, v1::EvaluationStatus::Ok as i32);
        let p = prepare(&req).unwrap();
        let direct = sim::evaluate(&p.phenotype, &p.settings).unwrap();
        assert_eq!(
            convert::outcome_from_proto(&resp).unwrap(),
            convert::Outcome::Evaluated(direct)
        );
        assert!(resp.wall_seconds > 0.0);
    }

    #[test]
    fn trajectories_come_back_when_asked_for() {
        let req = request(Settings {
            record_trajectory: true,
            ..short()
        });
        let resp = evaluate(&req).unwrap();
        let p = prepare(&req).unwrap();
        let direct = sim::evaluate(&p.phenotype, &p.settings).unwrap();
        assert!(!direct.trajectory.is_empty());
        assert_eq!(resp.trajectory.len(), direct.trajectory.len());
        assert_eq!(
            convert::outcome_from_proto(&resp).unwrap(),
            convert::Outcome::Evaluated(direct)
        );
    }

    #[test]
    fn bad_requests_are_rejected_naming_the_problem() {
        let mut req = request(short());
        req.sim.as_mut().unwrap().timestep = 0.0;
        let err = evaluate(&req).unwrap_err();
        assert!(
            err.to_string().starts_with("settings.timestep = 0"),
            "{err}"
        );

        let mut req = request(short());
        req.decode.as_mut().unwrap().max_modules = 3;
        let err = evaluate(&req).unwrap_err();
        assert!(
            err.to_string().contains("more than the limit of 3"),
            "{err}"
        );
    }

    #[test]
    fn a_joint_on_a_joint_is_refused_unless_the_request_allows_it() {
        let chain = robot::body::from_json(
            r#"{"module":"core","children":{"front":{"module":"joint","rotation":0,
            "children":{"front":{"module":"joint","rotation":90}}}}}"#,
        )
        .unwrap();
        let genome = TreeGenome::from_body(&chain, &reference_gait(2)).unwrap();
        let job = |allow| EvaluateJob {
            individual_id: 3,
            seed: 1,
            genotype: Genotype::Tree(genome.clone()),
            decode: robot::DecodeSettings {
                allow_joint_on_joint: allow,
                ..robot::DecodeSettings::default()
            },
            settings: short(),
        };
        let err = evaluate(&convert::evaluate_request(&job(false))).unwrap_err();
        assert!(matches!(err, Rejection::Decode(_)), "{err:?}");
        assert!(
            err.to_string()
                .contains("joint at core.front.front hangs on a joint"),
            "{err}"
        );
        let resp = evaluate(&convert::evaluate_request(&job(true))).unwrap();
        assert_eq!(resp.status, v1::EvaluationStatus::Ok as i32);
    }
}
