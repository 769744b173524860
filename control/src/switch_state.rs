//! What the path-holding modes carry from step to step: the Path Switch's beliefs, candidates
//! and transitions, and the transitions that enter a path ([`SwitchState`]). The laws that
//! update it are in [`crate::path_switch`].

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::belief::Beliefs;
use crate::candidates::Candidate;
use crate::signals::SwitchEvent;
use crate::transition::Transition;

/// How a path-holding mode begins at its next step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Start {
    /// Start the path controller at once (a controller constructed in this mode).
    Direct,
    /// Enter the path with a transition, unless its controller already runs (a mode change).
    Enter,
}

/// The state of the path-holding modes (the Path Switch's beliefs and transitions; the
/// transitions that enter a path).
#[derive(Debug, PartialEq, Serialize, Deserialize)]
pub struct SwitchState {
    /// The active path.
    pub active: usize,
    /// The beliefs (4.35).
    pub beliefs: Beliefs,
    /// The running transition and its target path.
    pub transition: Option<(Transition, usize)>,
    /// The running transition enters a path from off the paths (a mode change) rather than
    /// switching between two paths.
    pub entering: bool,
    /// Desired belief rates (4.34)/(4.38).
    pub(crate) bhat: Vec<f64>,
    /// Candidates (4.30) of the last step.
    pub(crate) candidates: Vec<Option<Candidate>>,
    /// Switching forces (4.37).
    pub(crate) switching_force: Vec<Vector3<f64>>,
    /// Force mismatches (4.38).
    pub(crate) mismatch: Vec<f64>,
    /// Events so far.
    pub event_count: u64,
    /// The latest event.
    pub last_event: Option<SwitchEvent>,
    /// Set by construction or a mode change: how to begin at the next step.
    pub(crate) start: Option<Start>,
    /// A target whose transition was refused: not planned again until its belief falls below
    /// the threshold.
    pub refused: Option<usize>,
    /// The path whose controller produced the last step's torque (no transition running).
    pub following: Option<usize>,
    /// A switch whose target's reachability is being checked: the target path and theta-bar*.
    pub planning: Option<(usize, f64)>,
}

crate::clone_reusing!(SwitchState {
    active,
    beliefs,
    transition,
    entering,
    bhat,
    candidates,
    switching_force,
    mismatch,
    event_count,
    last_event,
    start,
    refused,
    following,
    planning,
});

impl SwitchState {
    /// The state for `n` paths, beginning directly at the next step.
    pub fn new(n: usize) -> Self {
        Self {
            active: 0,
            beliefs: Beliefs::one_hot(n, 0),
            transition: None,
            entering: false,
            bhat: vec![0.0; n],
            candidates: vec![None; n],
            switching_force: vec![Vector3::zeros(); n],
            mismatch: vec![0.0; n],
            event_count: 0,
            last_event: None,
            start: Some(Start::Direct),
            refused: None,
            following: None,
            planning: None,
        }
    }

    /// The length of every per-path vector, named (a restored snapshot must match).
    pub fn lengths(&self) -> [(&'static str, usize); 6] {
        [
            ("switch.beliefs", self.beliefs.b.len()),
            ("switch.belief_rates", self.beliefs.rates.len()),
            ("switch.bhat", self.bhat.len()),
            ("switch.candidates", self.candidates.len()),
            ("switch.switching_force", self.switching_force.len()),
            ("switch.mismatch", self.mismatch.len()),
        ]
    }

    pub(crate) fn push_event(&mut self, e: SwitchEvent) {
        self.event_count += 1;
        self.last_event = Some(e);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_name_each_per_path_vector_with_its_length() {
        // A restored snapshot is checked against these: each entry must follow its own vector.
        let fresh = SwitchState::new(3);
        let names = [
            "switch.beliefs",
            "switch.belief_rates",
            "switch.bhat",
            "switch.candidates",
            "switch.switching_force",
            "switch.mismatch",
        ];
        assert_eq!(fresh.lengths(), names.map(|n| (n, 3)));
        type Grow = fn(&mut SwitchState);
        let grow: [Grow; 6] = [
            |s| s.beliefs.b.push(0.0),
            |s| s.beliefs.rates.push(0.0),
            |s| s.bhat.push(0.0),
            |s| s.candidates.push(None),
            |s| s.switching_force.push(Vector3::zeros()),
            |s| s.mismatch.push(0.0),
        ];
        for (k, g) in grow.iter().enumerate() {
            let mut s = SwitchState::new(3);
            g(&mut s);
            let want: Vec<_> = (0..6).map(|i| (names[i], if i == k { 4 } else { 3 })).collect();
            assert_eq!(s.lengths().to_vec(), want, "{}", names[k]);
        }
    }
}
