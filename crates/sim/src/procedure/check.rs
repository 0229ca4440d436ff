//! Stage 5: the grasp check at the true final contacts.

use super::{ControlRun, ProcedureError};
use crate::scene::Experiment;
use rollgrasp_control::{GraspCheck, check_grasp};

/// Stage 5: checks the grasp at the true final contacts of `run` with the scene's friction
/// and normal tolerance: the inward normals opposite within the tolerance and the chord inside
/// both friction cones.
pub fn check(experiment: &Experiment, run: &ControlRun) -> Result<GraspCheck, ProcedureError> {
    check_grasp(
        &experiment.hand().object,
        run.final_state.s,
        run.final_state.s_bar,
        &experiment.grasp().check_options(),
    )
    .map_err(|error| ProcedureError::Check {
        origin: experiment.origin().to_string(),
        error,
    })
}
