//! Evaluate requests and responses, traits and poses.

use super::ConvertError;
use super::settings::{
    decode_settings_from_proto, decode_settings_to_proto, sim_settings_from_proto,
    sim_settings_to_proto,
};
use super::tree::{genotype_from_proto, genotype_to_proto};
use crate::v1;
use evaluation::{Evaluation, Pose, Settings, SimFailure, Traits};
use robot::{DecodeSettings, Genotype, Morphology};

/// Everything one evaluation needs: what an `EvaluateRequest` carries, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct EvaluateJob {
    /// The individual, echoed in the response.
    pub individual_id: u64,
    /// The individual's seed.
    pub seed: u64,
    /// What to decode.
    pub genotype: Genotype,
    /// How to decode the genotype (module limit, and the L-system encoding's brain settings).
    pub decode: DecodeSettings,
    /// How to simulate.
    pub settings: Settings,
}

/// A job as a request message.
pub fn evaluate_request(job: &EvaluateJob) -> v1::EvaluateRequest {
    v1::EvaluateRequest {
        individual_id: job.individual_id,
        seed: job.seed,
        genotype: Some(genotype_to_proto(&job.genotype)),
        decode: Some(decode_settings_to_proto(&job.decode)),
        sim: Some(sim_settings_to_proto(&job.settings)),
    }
}

/// A job from a request; settings are checked first, so a bad genotype is reported with a valid limit.
pub fn job_from_proto(req: &v1::EvaluateRequest) -> Result<EvaluateJob, ConvertError> {
    let decode = req
        .decode
        .as_ref()
        .ok_or(ConvertError::Missing("decode settings"))?;
    let decode = decode_settings_from_proto(decode)?;
    let sim = req
        .sim
        .as_ref()
        .ok_or(ConvertError::Missing("sim settings"))?;
    let settings = sim_settings_from_proto(sim)?;
    let genotype = req
        .genotype
        .as_ref()
        .ok_or(ConvertError::Missing("genotype"))?;
    let genotype = genotype_from_proto(genotype, decode.max_modules)?;
    Ok(EvaluateJob {
        individual_id: req.individual_id,
        seed: req.seed,
        genotype,
        decode,
        settings,
    })
}

/// What came back from a worker for one individual.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// The simulation ran to the end.
    Evaluated(Evaluation),
    /// The simulation blew up; the worker's reason.
    Failed(String),
}

/// The response for a finished (or failed) simulation.
pub fn evaluate_response(
    individual_id: u64,
    result: &Result<Evaluation, SimFailure>,
    wall_seconds: f64,
) -> v1::EvaluateResponse {
    match result {
        Ok(e) => v1::EvaluateResponse {
            individual_id,
            status: v1::EvaluationStatus::Ok as i32,
            traits: Some(traits_to_proto(&e.traits)),
            failure: String::new(),
            trajectory: e.trajectory.iter().map(pose_to_proto).collect(),
            wall_seconds,
        },
        Err(f) => v1::EvaluateResponse {
            individual_id,
            status: v1::EvaluationStatus::Failed as i32,
            traits: None,
            failure: f.to_string(),
            trajectory: Vec::new(),
            wall_seconds,
        },
    }
}

/// The outcome a response reports.
pub fn outcome_from_proto(resp: &v1::EvaluateResponse) -> Result<Outcome, ConvertError> {
    match v1::EvaluationStatus::try_from(resp.status) {
        Ok(v1::EvaluationStatus::Ok) => {
            let traits = resp
                .traits
                .as_ref()
                .ok_or(ConvertError::Missing("traits of an OK evaluation"))?;
            Ok(Outcome::Evaluated(Evaluation {
                traits: traits_from_proto(traits)?,
                trajectory: resp.trajectory.iter().map(pose_from_proto).collect(),
            }))
        }
        Ok(v1::EvaluationStatus::Failed) => {
            if resp.failure.is_empty() {
                Err(ConvertError::Missing(
                    "failure reason of a FAILED evaluation",
                ))
            } else {
                Ok(Outcome::Failed(resp.failure.clone()))
            }
        }
        Ok(v1::EvaluationStatus::Unspecified) | Err(_) => Err(ConvertError::UnknownEnum {
            field: "evaluate_response.status",
            value: resp.status,
        }),
    }
}

/// Traits as a message.
pub fn traits_to_proto(t: &Traits) -> v1::Traits {
    let m = &t.morphology;
    v1::Traits {
        size: m.size,
        joints: m.joints,
        bricks: m.bricks,
        extent_x: m.extent[0],
        extent_y: m.extent[1],
        extent_z: m.extent[2],
        proportion: m.proportion,
        coverage: m.coverage,
        limbs: m.limbs,
        symmetry: m.symmetry,
        branching: m.branching,
        speed: t.speed,
        balance: t.balance,
    }
}

/// Traits from a message: a body has at least one module and one cell of extent, and no trait is NaN or
/// infinite (a worker reports a blown-up simulation as FAILED, never as a number).
pub fn traits_from_proto(t: &v1::Traits) -> Result<Traits, ConvertError> {
    let positive = |field, value: u32| {
        if value >= 1 {
            Ok(value)
        } else {
            Err(ConvertError::BadValue {
                field,
                value: f64::from(value),
                expected: "at least 1",
            })
        }
    };
    let finite = |field, value: f64| {
        if value.is_finite() {
            Ok(value)
        } else {
            Err(ConvertError::BadValue {
                field,
                value,
                expected: "a finite number",
            })
        }
    };
    Ok(Traits {
        morphology: Morphology {
            size: positive("traits.size", t.size)?,
            joints: t.joints,
            bricks: t.bricks,
            extent: [
                positive("traits.extent_x", t.extent_x)?,
                positive("traits.extent_y", t.extent_y)?,
                positive("traits.extent_z", t.extent_z)?,
            ],
            proportion: finite("traits.proportion", t.proportion)?,
            coverage: finite("traits.coverage", t.coverage)?,
            limbs: finite("traits.limbs", t.limbs)?,
            symmetry: finite("traits.symmetry", t.symmetry)?,
            branching: finite("traits.branching", t.branching)?,
        },
        speed: finite("traits.speed", t.speed)?,
        balance: finite("traits.balance", t.balance)?,
    })
}

/// A pose as a message.
pub fn pose_to_proto(p: &Pose) -> v1::Pose {
    v1::Pose {
        t: p.t,
        x: p.position[0],
        y: p.position[1],
        z: p.position[2],
        roll: p.rpy[0],
        pitch: p.rpy[1],
        yaw: p.rpy[2],
    }
}

/// A pose from a message (every value is a valid pose: a trajectory only describes what happened).
pub fn pose_from_proto(p: &v1::Pose) -> Pose {
    Pose {
        t: p.t,
        position: [p.x, p.y, p.z],
        rpy: [p.roll, p.pitch, p.yaw],
    }
}
