//! The entity-path convention: one tree, frames named, geometry under the frame it is in.
//!
//! ```text
//! world                          the scenario's inertial frame (z up)
//! world/terrain                  the simulated terrain (boxes), when a simulator publishes it
//! world/body                     true trunk pose (Transform3D world_from_body)
//! world/body/links/<link>        each URDF link (Transform3D body_from_link + its shapes)
//! world/body/depth_sensor        the sensor mount (body_from_sensor); .../cloud: the point cloud
//! world/estimate/body            the robot's estimated trunk pose (axes)
//! world/grid                     the height-map frame (world_from_grid: body x, y, yaw)
//! world/grid/heightmap           valid cells, coloured by height
//! world/grid/planes              plane cells, coloured by plane id; .../boundaries
//! world/grid/edges               cells removed by erosion (unsafe)
//! world/plan/footholds           the keyframe's footholds; .../candidates, .../support_polygon,
//!                                .../body_target (planned CoM)
//! world/control/grf              ground reaction force arrows at the feet
//! world/goal                     the current goal
//! maps/heightmap                 2D image of the height map
//! plots/...                      time series (body angles, CoM height, stair state, slip, MPC)
//! logs                           text: goal acks, fallbacks, health notes
//! ```

/// The simulated terrain.
pub const TERRAIN: &str = "world/terrain";
/// See the module docs.
pub const BODY: &str = "world/body";
/// Prefix of link entities.
pub const LINKS: &str = "world/body/links";
/// The depth sensor mount.
pub const DEPTH_SENSOR: &str = "world/body/depth_sensor";
/// The point cloud, in the sensor frame.
pub const CLOUD: &str = "world/body/depth_sensor/cloud";
/// Estimated trunk pose.
pub const ESTIMATE: &str = "world/estimate/body";
/// Height-map frame.
pub const GRID: &str = "world/grid";
/// Height-map cells.
pub const HEIGHT_MAP: &str = "world/grid/heightmap";
/// Plane cells.
pub const PLANES: &str = "world/grid/planes";
/// Plane boundaries.
pub const PLANE_BOUNDARIES: &str = "world/grid/planes/boundaries";
/// Edge cells.
pub const EDGES: &str = "world/grid/edges";
/// Keyframe footholds.
pub const FOOTHOLDS: &str = "world/plan/footholds";
/// Foothold candidates.
pub const CANDIDATES: &str = "world/plan/candidates";
/// Support polygon.
pub const SUPPORT_POLYGON: &str = "world/plan/support_polygon";
/// Planned body (CoM) target.
pub const BODY_TARGET: &str = "world/plan/body_target";
/// GRF arrows.
pub const GRF: &str = "world/control/grf";
/// Goal marker.
pub const GOAL: &str = "world/goal";
/// 2D height map.
pub const HEIGHT_MAP_IMAGE: &str = "maps/heightmap";
/// Stair phase and geometry plots.
pub const PLOT_STAIRS: &str = "plots/stairs";
/// Body angle plots (deg).
pub const PLOT_BODY: &str = "plots/body";
/// Foot slip plots (m).
pub const PLOT_SLIP: &str = "plots/slip";
/// MPC solve time (ms).
pub const PLOT_MPC: &str = "plots/mpc/solve_ms";
/// Text log.
pub const LOGS: &str = "logs";
