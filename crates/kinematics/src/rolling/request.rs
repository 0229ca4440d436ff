//! What a caller's request must satisfy before a march starts: finite states, times in one
//! direction, positive ODE tolerances. Each refusal names the value and what is allowed.

use super::state::State;
use crate::error::KinematicsError;

/// Every component of a state a march starts from is finite.
pub(super) fn check_finite_state(state: &State) -> Result<(), KinematicsError> {
    for (name, v) in state.fields() {
        if !v.is_finite() {
            return Err(KinematicsError::InvalidRequest(format!(
                "state.{name} = {v} must be finite"
            )));
        }
    }
    Ok(())
}

/// Whether `times` run forward from `t0` (judged by the last one, which must be finite).
pub(super) fn check_direction(times: &[f64], t0: f64) -> Result<bool, KinematicsError> {
    Ok(match times.last() {
        Some(&t) if t.is_finite() => t >= t0,
        Some(&t) => {
            return Err(KinematicsError::InvalidRequest(format!(
                "time {t} is not finite"
            )));
        }
        None => true,
    })
}

/// `times` are finite and ordered from `t0` in the given direction.
pub(super) fn check_times(times: &[f64], t0: f64, forward: bool) -> Result<(), KinematicsError> {
    let mut prev = t0;
    for (k, &t) in times.iter().enumerate() {
        let ordered = if forward { t >= prev } else { t <= prev };
        if !t.is_finite() || !ordered {
            return Err(KinematicsError::InvalidRequest(format!(
                "times[{k}] = {t} must be finite and {} (previous {prev})",
                if forward {
                    "not before the previous time"
                } else {
                    "not after the previous time"
                }
            )));
        }
        prev = t;
    }
    Ok(())
}

/// The ODE path's relative and absolute tolerances are positive and finite.
pub(super) fn check_tolerances(rtol: f64, atol: f64) -> Result<(), KinematicsError> {
    if !(rtol.is_finite() && rtol > 0.0 && atol.is_finite() && atol > 0.0) {
        return Err(KinematicsError::InvalidRequest(format!(
            "ODE tolerances must be positive and finite, got rtol = {rtol}, atol = {atol}"
        )));
    }
    Ok(())
}
