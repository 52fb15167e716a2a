//! The order in which pending evaluations go to free worker slots, across every run the pool serves: by lap
//! (each run's generation: a run never takes a slot while a run a lap behind it has an evaluation waiting),
//! then the largest expected body first (so that a generation's last evaluations to start are small ones),
//! then the run's order, then the order jobs were handed in. An evaluation sent back to the front (taken off a
//! set-aside worker, or refused by a full one) goes before all the others. The order never changes a result,
//! only when it is ready.

use std::cmp::Reverse;
use std::collections::BTreeSet;

/// Where a pending evaluation stands in line; smaller goes first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Place {
    /// Sent back to the front of the line.
    pub front: Reverse<bool>,
    /// Its run's lap: the generation the evaluation belongs to.
    pub lap: u32,
    /// Its expected cost (modules of the decoded body), the largest first.
    pub cost: Reverse<usize>,
    /// Its run's order among the runs the pool serves.
    pub run: u64,
    /// The order the pool took it in (unique).
    pub job: u64,
}

impl Place {
    /// A job's place in line when first handed in.
    pub fn new(lap: u32, cost: usize, run: u64, job: u64) -> Place {
        Place {
            front: Reverse(false),
            lap,
            cost: Reverse(cost),
            run,
            job,
        }
    }

    /// The same job sent back to the front of the line.
    pub fn to_front(self) -> Place {
        Place {
            front: Reverse(true),
            ..self
        }
    }
}

/// The pending evaluations in the order they go to workers.
#[derive(Debug, Default)]
pub struct Queue {
    line: BTreeSet<Place>,
}

impl Queue {
    /// Puts `place` in line.
    pub fn push(&mut self, place: Place) {
        self.line.insert(place);
    }

    /// The next in line.
    pub fn front(&self) -> Option<Place> {
        self.line.first().copied()
    }

    /// Takes the next in line out.
    pub fn pop_front(&mut self) -> Option<Place> {
        self.line.pop_first()
    }

    /// Evaluations waiting.
    pub fn len(&self) -> usize {
        self.line.len()
    }

    /// Whether none waits.
    pub fn is_empty(&self) -> bool {
        self.line.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn order(places: &[Place]) -> Vec<u64> {
        let mut q = Queue::default();
        for p in places {
            q.push(*p);
        }
        std::iter::from_fn(|| q.pop_front())
            .map(|p| p.job)
            .collect()
    }

    #[test]
    fn laps_go_first_then_the_largest_body_then_the_run_then_the_job() {
        let places = [
            Place::new(1, 50, 0, 0),
            Place::new(0, 3, 1, 1),
            Place::new(0, 7, 2, 2),
            Place::new(0, 7, 1, 3),
            Place::new(0, 3, 1, 4),
            Place::new(2, 99, 3, 5),
        ];
        assert_eq!(order(&places), [3, 2, 1, 4, 0, 5]);
    }

    #[test]
    fn a_job_sent_back_to_the_front_goes_before_every_lap() {
        let places = [
            Place::new(0, 9, 0, 0),
            Place::new(3, 1, 0, 1).to_front(),
            Place::new(0, 8, 0, 2),
            Place::new(1, 1, 1, 3).to_front(),
        ];
        assert_eq!(order(&places), [3, 1, 0, 2]);
    }
}
