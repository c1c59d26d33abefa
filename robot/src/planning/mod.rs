//! Motion planning: the crawl gait, footholds, body pose, keyframes and trajectories.

pub mod body_pose;
pub mod footstep;
pub mod gait;
pub mod trajectory;

pub use body_pose::{BodyPose, BodyPoseConfig, BodyPoseQuery, plan_body_pose};
pub use footstep::{Candidate, FootstepConfig, FootstepQuery, NoFoothold, plan_foothold};
pub use gait::{CrawlGait, CrawlTiming, GaitPhase};
pub use trajectory::{SwingTrajectory, min_jerk};
