//! A robot's whole controller as a table: every joint's target at every control tick of an evaluation.

use super::{joint_name, num};
use crate::controller::Controller;
use crate::episode;
use crate::{Settings, SimFailure, geometry};
use robot::Phenotype;
use std::fmt::Write;

/// The joint targets of one evaluation, at the control ticks the episode issues them.
#[derive(Debug, Clone, PartialEq)]
pub struct Gait {
    /// Time of each tick (s); a target holds until the next tick.
    pub times: Vec<f64>,
    /// Targets of every joint at each tick (rad), in body joint order.
    pub targets: Vec<Vec<f64>>,
}

impl Gait {
    /// The targets `phenotype`'s brain gives its joints over an evaluation with `settings`: the ticks
    /// the episode issues (`k / control_rate` up to the last physics step), as the servos receive them.
    pub fn of(phenotype: &Phenotype, settings: &Settings) -> Result<Gait, SimFailure> {
        settings.validate()?;
        let joints = phenotype.body.joint_count();
        let mut controller = Controller::for_run(&phenotype.brain, joints, settings)?;
        let dt = settings.timestep;
        let last_step = (episode::step_count(settings) - 1) as f64 * dt;
        let mut gait = Gait {
            times: Vec::new(),
            targets: Vec::new(),
        };
        let mut out = vec![0.0; joints];
        // Every tick the episode issues: those due by its last step.
        for k in (0u64..).take_while(|&k| episode::is_due(k, settings.control_rate, last_step, dt))
        {
            let t = k as f64 / settings.control_rate;
            controller.targets(t, &mut out);
            controller.advance();
            gait.times.push(t);
            gait.targets
                .push(out.iter().map(|x| x * geometry::JOINT_RANGE).collect());
        }
        Ok(gait)
    }

    /// The gait as CSV: `#` comment lines (provenance and how to read it), a header `t,joint0,...`, one
    /// row per tick; every number reads back as the same `f64`.
    pub fn to_csv(&self, provenance: &str) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "# {}", provenance.replace('\n', " "));
        let _ = writeln!(
            s,
            "# Joint targets (rad) at each control tick t (s); each holds until the next tick. Columns are the models' joints."
        );
        let joints = self.targets.first().map_or(0, Vec::len);
        let header: Vec<String> = std::iter::once("t".to_string())
            .chain((0..joints).map(joint_name))
            .collect();
        let _ = writeln!(s, "{}", header.join(","));
        for (t, row) in self.times.iter().zip(&self.targets) {
            let cells: Vec<String> = std::iter::once(num(*t))
                .chain(row.iter().map(|&x| num(x)))
                .collect();
            let _ = writeln!(s, "{}", cells.join(","));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use robot::brain::reference_gait;
    use robot::{Body, Brain};

    fn arm() -> Phenotype {
        let tree = robot::body::from_json(
            r#"{"module":"core","children":{"front":{"module":"joint","rotation":0,
                "children":{"front":{"module":"brick","rotation":0}}}}}"#,
        )
        .unwrap();
        Phenotype {
            body: Body::build(&tree).unwrap(),
            brain: Brain::Oscillators(reference_gait(1)),
        }
    }

    #[test]
    fn thirty_seconds_at_eight_hertz_are_240_ticks_of_the_controllers_targets() {
        let settings = Settings::default();
        let gait = Gait::of(&arm(), &settings).unwrap();
        assert_eq!(gait.times.len(), 240);
        assert_eq!(gait.times[239], 29.875);
        let controller = Controller::new(&arm().brain, 1, 0.125, settings.cpg_output).unwrap();
        let mut out = [0.0];
        controller.targets(1.5, &mut out);
        assert_eq!(gait.targets[12], vec![out[0] * geometry::JOINT_RANGE]);
    }

    #[test]
    fn the_csv_reads_back_to_the_same_numbers() {
        let gait = Gait::of(&arm(), &Settings::default()).unwrap();
        let csv = gait.to_csv("test");
        let rows: Vec<&str> = csv.lines().filter(|l| !l.starts_with('#')).collect();
        assert_eq!(rows[0], "t,joint0");
        for (line, (t, row)) in rows[1..].iter().zip(gait.times.iter().zip(&gait.targets)) {
            let cells: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
            assert_eq!(cells, [vec![*t], row.clone()].concat());
        }
    }
}
