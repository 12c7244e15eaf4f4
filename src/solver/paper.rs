//! (stub: to be written) The paper's scheme.
use super::{SchemeOutcome, SolverParams, StopReason};
use crate::foam::Foam;

pub(crate) fn relax(_foam: &mut Foam, _params: &SolverParams) -> SchemeOutcome {
    SchemeOutcome {
        stop: StopReason::IterationCap,
        iterations: 0,
        contact_changes: 0,
        action_reaction_residual: 0.0,
    }
}
