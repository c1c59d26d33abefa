//! Goal intake: validate a goal against the robot's situation and answer with an acknowledgement.

use foothold_protocol::{Goal, GoalAck, GoalPlan, GoalRejection, Header};

/// Limits on the goals the robot accepts.
#[derive(Clone, Debug, PartialEq)]
pub struct GoalPolicy {
    /// Farthest goal accepted, m (horizontal distance from the robot). Default: 20 m.
    pub max_distance_m: f64,
}

impl Default for GoalPolicy {
    fn default() -> Self {
        GoalPolicy {
            max_distance_m: 20.0,
        }
    }
}

/// The robot's situation when a goal arrives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GoalContext {
    /// Body position in the world, m (x, y).
    pub body_xy_m: [f64; 2],
    /// Why walking is unsafe now, if it is (fallen, no estimate, ...).
    pub unsafe_reason: Option<&'static str>,
}

/// Checks `goal` and returns the acknowledgement; `Ok(plan)` in it means the goal is accepted.
pub fn review_goal(
    goal: &Goal,
    policy: &GoalPolicy,
    context: &GoalContext,
    header: Header,
) -> GoalAck {
    let result = (|| {
        goal.validate()?;
        if let Some(why) = context.unsafe_reason {
            return Err(GoalRejection::Unsafe(why.to_owned()));
        }
        let dx = goal.x_m - context.body_xy_m[0];
        let dy = goal.y_m - context.body_xy_m[1];
        let distance_m = dx.hypot(dy);
        if distance_m > policy.max_distance_m {
            return Err(GoalRejection::OutOfRange {
                distance_m,
                limit_m: policy.max_distance_m,
            });
        }
        Ok(GoalPlan {
            distance_m,
            heading_rad: if distance_m > 1e-9 { dy.atan2(dx) } else { 0.0 },
        })
    })();
    GoalAck {
        header,
        goal_id: goal.id,
        goal_x_m: goal.x_m,
        goal_y_m: goal.y_m,
        result: Some(result),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn context() -> GoalContext {
        GoalContext {
            body_xy_m: [1.0, 1.0],
            unsafe_reason: None,
        }
    }

    fn goal(x_m: f64, y_m: f64) -> Goal {
        Goal {
            x_m,
            y_m,
            ..Goal::default()
        }
    }

    #[test]
    fn a_reachable_goal_is_accepted_with_distance_and_heading() {
        let ack = review_goal(
            &goal(1.0, 3.0),
            &GoalPolicy::default(),
            &context(),
            Header::default(),
        );
        let plan = ack.result.expect("answered").expect("accepted");
        assert!((plan.distance_m - 2.0).abs() < 1e-12);
        assert!((plan.heading_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn nan_far_and_unsafe_goals_are_rejected_with_reasons() {
        let policy = GoalPolicy::default();
        let nan = review_goal(&goal(f64::NAN, 0.0), &policy, &context(), Header::default());
        assert_eq!(nan.result, Some(Err(GoalRejection::NotFinite)));
        let far = review_goal(&goal(100.0, 1.0), &policy, &context(), Header::default());
        assert!(matches!(
            far.result,
            Some(Err(GoalRejection::OutOfRange { .. }))
        ));
        let fallen = GoalContext {
            unsafe_reason: Some("fallen"),
            ..context()
        };
        let ack = review_goal(&goal(2.0, 1.0), &policy, &fallen, Header::default());
        assert_eq!(
            ack.result,
            Some(Err(GoalRejection::Unsafe("fallen".into())))
        );
    }
}
