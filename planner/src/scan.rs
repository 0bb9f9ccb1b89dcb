//! The entry of stripmap planning: the rules of a request, then the motion its profile
//! asks for.

use crate::PlanError;
use crate::meander::{CartesianLimits, time_optimal_plan};
use crate::stripmap::{Plan, Profile, StripmapRequest, sampling, trapezoid_plan};

/// Plan a stripmap acquisition (see the module docs): a meander of trapezoids
/// ([`Profile::Trapezoid`]) or the time-optimal meander ([`Profile::TimeOptimal`]) under
/// a head acceleration limit of (cruise speed) / `accel_time_s` on each world axis, the
/// model for a carrier without an arm model. With the arm's model, plan through
/// [`TimeOptimalPlanner`](crate::TimeOptimalPlanner) instead, whose limits are the
/// joints'.
pub fn plan_stripmap(req: &StripmapRequest) -> Result<Plan, PlanError> {
    let smp = sampling(req)?;
    match req.profile {
        Profile::Trapezoid if req.steering.is_circular() => Err(crate::PlanError::OutOfRange {
            name: "profile",
            value: f64::NAN,
            reason: "the trapezoid plan flies straight lines: an arc mode is time-optimal",
        }),
        Profile::Trapezoid => trapezoid_plan(req, &smp),
        Profile::TimeOptimal => {
            let limits = CartesianLimits {
                accel_mps2: smp.speed / smp.ta,
            };
            time_optimal_plan(req, &smp, &limits)
        }
    }
}
