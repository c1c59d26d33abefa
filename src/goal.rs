//! `foothold goal X Y [--yaw R]`: publish a goal and wait for the robot's acknowledgement.

use std::process::ExitCode;
use std::time::Duration;

use anyhow::{Context, bail};
use clap::Args;
use foothold_protocol::transport::{NodeRole, TypedPublisher, TypedSubscriber, open_session};
use foothold_protocol::{Goal, GoalAck, Header, Keys, Stamp, frames};

use crate::NetworkArgs;

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct GoalArgs {
    /// Goal x in the world frame, m.
    x_m: f64,
    /// Goal y in the world frame, m.
    y_m: f64,
    /// Heading to hold at the goal, rad.
    #[arg(long)]
    yaw: Option<f64>,
    /// An id the acknowledgement echoes (default: the current time in ms).
    #[arg(long)]
    id: Option<u64>,
    /// How long to wait for a subscriber (the robot) to appear, s.
    #[arg(long, default_value_t = 5.0)]
    connect_timeout_s: f64,
    /// How long to wait for the robot's acknowledgement, s (0: do not wait).
    #[arg(long, default_value_t = 3.0)]
    ack_timeout_s: f64,
}

pub fn run(args: &GoalArgs, network: &NetworkArgs) -> anyhow::Result<ExitCode> {
    let goal = Goal {
        header: Header::new(Stamp::wall_now(), frames::WORLD, 0),
        id: args
            .id
            .unwrap_or_else(|| (Stamp::wall_now().ns / 1_000_000) as u64),
        x_m: args.x_m,
        y_m: args.y_m,
        yaw_rad: args.yaw,
    };
    if let Err(why) = goal.validate() {
        bail!(
            "refusing to send goal ({}, {}, yaw {:?}): {why}",
            args.x_m,
            args.y_m,
            args.yaw
        );
    }
    for (name, value) in [
        ("connect", args.connect_timeout_s),
        ("ack", args.ack_timeout_s),
    ] {
        if !(value.is_finite() && value >= 0.0) {
            bail!("--{name}-timeout-s must be a non-negative number of seconds, got {value}");
        }
    }
    let keys = Keys::new(&network.robot_name)?;
    let session = open_session(NodeRole::Client, &network.zenoh()).context("opening zenoh")?;
    let acks = TypedSubscriber::<GoalAck>::fifo(&session, keys.goal_ack())?;
    let publisher = TypedPublisher::<Goal>::new(&session, keys.goal())?;
    if !publisher.wait_for_subscriber(Duration::from_secs_f64(args.connect_timeout_s)) {
        bail!(
            "no subscriber on {} within {} s: is the robot running (same --port-base / --zenoh-config)?",
            keys.goal(),
            args.connect_timeout_s
        );
    }
    publisher.put(&goal)?;
    eprintln!(
        "sent goal {} to ({:.3}, {:.3}) on {}",
        goal.id,
        goal.x_m,
        goal.y_m,
        keys.goal()
    );
    if args.ack_timeout_s == 0.0 {
        return Ok(ExitCode::SUCCESS);
    }
    let deadline = std::time::Instant::now() + Duration::from_secs_f64(args.ack_timeout_s);
    while let Some(left) = deadline.checked_duration_since(std::time::Instant::now()) {
        match acks.recv_timeout(left)? {
            Some(Ok(ack)) if ack.goal_id == goal.id => {
                return Ok(match ack.result {
                    Some(Ok(plan)) => {
                        println!(
                            "accepted: {:.2} m away, heading {:.1} deg",
                            plan.distance_m,
                            plan.heading_rad.to_degrees()
                        );
                        ExitCode::SUCCESS
                    }
                    Some(Err(why)) => {
                        println!("rejected: {why}");
                        ExitCode::from(3)
                    }
                    None => {
                        println!("acknowledged without a result");
                        ExitCode::SUCCESS
                    }
                });
            }
            Some(_) => continue,
            None => break,
        }
    }
    eprintln!(
        "no acknowledgement within {} s (the goal was published)",
        args.ack_timeout_s
    );
    Ok(ExitCode::SUCCESS)
}
