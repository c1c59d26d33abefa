//! The default layout: what a roboticist wants at first glance.
//!
//! Left, large: the 3D scene (terrain, robot, cloud, height map, planes, edges, footholds,
//! support polygon, CoM target, GRF arrows). Right: the 2D height map on top; below it tabs of
//! time series (body roll/pitch/yaw, CoM height, stair state, foot slip, MPC solve time) and the
//! text log.

use rerun::RecordingStream;
use rerun::blueprint::{
    Blueprint, BlueprintActivation, Horizontal, Spatial2DView, Spatial3DView, Tabs, TextLogView,
    TimeSeriesView, Vertical,
};

use crate::entities as e;

/// The default blueprint.
pub fn default_blueprint() -> Blueprint {
    let scene = Spatial3DView::new("scene").with_origin("world");
    let map = Spatial2DView::new("height map").with_origin(e::HEIGHT_MAP_IMAGE);
    let plots = Tabs::new([
        TimeSeriesView::new("body roll/pitch/yaw (deg)")
            .with_origin(e::PLOT_BODY)
            .with_contents(["$origin/roll_deg", "$origin/pitch_deg", "$origin/yaw_deg"])
            .into(),
        TimeSeriesView::new("CoM height (m)")
            .with_origin(e::PLOT_BODY)
            .with_contents(["$origin/com_height_m"])
            .into(),
        TimeSeriesView::new("stair state")
            .with_origin(e::PLOT_STAIRS)
            .into(),
        TimeSeriesView::new("foot slip (m)")
            .with_origin(e::PLOT_SLIP)
            .into(),
        TimeSeriesView::new("MPC solve (ms)")
            .with_origin(e::PLOT_MPC)
            .into(),
    ]);
    let right = Vertical::new([
        map.into(),
        plots.into(),
        TextLogView::new("log").with_origin(e::LOGS).into(),
    ])
    .with_row_shares([0.35, 0.45, 0.2]);
    Blueprint::new(Horizontal::new([scene.into(), right.into()]).with_column_shares([0.62, 0.38]))
}

/// Sends the default blueprint to `rec`, active and default.
pub fn send_default_blueprint(rec: &RecordingStream) -> Result<(), rerun::RecordingStreamError> {
    default_blueprint().send(rec, BlueprintActivation::default())
}
