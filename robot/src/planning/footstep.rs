//! Footstep planning (the paper's Eq. 1-2): score the safe height-map cells around a leg's nominal
//! foothold and pick the best.
//!
//! `score = w_frict * c_frict + w_kin * c_kin + w_dist * c_dist + w_edge * c_edge`, each term in
//! `[0, 1]`:
//! - `c_frict`: how far inside the friction cone the cell's slope is, `1 - tan(tilt) / mu`; a
//!   slope steeper than the cone (`tan(tilt) >= mu`) is never chosen. Friction also sets the
//!   search region: its radius shrinks linearly from `search_radius_max_m` at `mu_ref` to
//!   `search_radius_min_m` at `mu = 0`, so on slippery ground the feet stay close to the nominal
//!   stance where the legs push most vertically.
//! - `c_kin`: reach margin from the planned body pose: 1 while the hip-to-foot distance is
//!   within `comfortable_extension` of the leg's reach, falling linearly to 0 at full reach
//!   (no candidate beyond it); the winner is then checked by inverse kinematics.
//! - `c_dist`: `1 - d / r` with `d` the distance to the nominal foothold and `r` the radius.
//! - `c_edge`: `min(distance_to_edge / edge_distance_ref_m, 1)` from the eroded map; cells
//!   nearer an edge than `min_edge_distance_m` are not candidates at all.
//!
//! The `baseline` planner is the same with friction left out: a fixed radius and `c_frict = 1`
//! wherever the slope is standable.
//!
//! A region with no safe, reachable cell is widened before the leg is refused (over stepping
//! stones the nominal foothold often lies above a gap): a friction-shrunk region to the full
//! one first, then by 1.5x, twice, by default. Optionally (`edge_clearance_m`), cells clear of
//! edges rank above all nearer ones in a region: the first safe ring's centre can be as little
//! as half a cell from the real rim (where the drop beyond is occluded, the cell holding the
//! rim is binned at the top's height and joins the plane), and on slippery ground a foot on a
//! rim slides off it.

use nalgebra::{Isometry3, Point3, Vector3};

use crate::kinematics::{IkConfig, LegKinematics};
use crate::perception::TerrainOutput;

/// Weights and search region of the footstep planner.
#[derive(Clone, Debug, PartialEq)]
pub struct FootstepConfig {
    /// Weight of the friction term. Default 10.
    pub w_frict: f64,
    /// Weight of the kinematic term. Default 10.
    pub w_kin: f64,
    /// Weight of the distance-to-nominal term. Default 1.
    pub w_dist: f64,
    /// Weight of the edge-distance term. Default 1.
    pub w_edge: f64,
    /// Search radius at `mu >= mu_ref` (and always for the baseline), m. Default 0.10.
    pub search_radius_max_m: f64,
    /// Search radius at `mu = 0`, m. Default 0.04.
    pub search_radius_min_m: f64,
    /// Friction at and above which the full radius is used. Default 0.8.
    pub mu_ref: f64,
    /// Distance to an edge that earns the full edge score, m. Default 0.06.
    pub edge_distance_ref_m: f64,
    /// Steepest cell slope ever stepped on, rad (also for the baseline). Default 0.35 (20 deg).
    pub max_slope_rad: f64,
    /// Fraction of the leg's reach up to which the kinematic score is full. Default 0.85.
    pub comfortable_extension: f64,
    /// Include friction (the method) or leave it out (the baseline). Default true.
    pub friction_aware: bool,
    /// Smallest distance of a chosen cell from the nearest unsafe cell, m. Default 0. On 3 cm
    /// cells a safe cell centre lies 4.5-7.5 cm from a rim whose drop the sensor sees (the cell
    /// holding the rim straddles the drop and drops out of the plane), but only 1.5-4.5 cm from
    /// one whose drop is occluded (that cell is binned at the top's height and joins the plane
    /// as its edge). A hard margin of one cell empties Stairs II's narrow treads; see
    /// [`Self::edge_clearance_m`] for the soft preference.
    pub min_edge_distance_m: f64,
    /// Cells at least this far from an edge, m, rank above every nearer one in the same
    /// region (0 turns this off). Default 0. At 0.045 (from the second safe ring inwards), with
    /// the swing hold on (`RobotConfig::swing_hold_fraction` 0.15, touchdown depth 0.005 m),
    /// the robot crossed the stones at mu 0.2 in 9 of 10 seeds instead of 6, but climbed
    /// Stairs II at mu 0.2 in 6 of 10 instead of 9: on narrow treads it moves the feet off the
    /// nosing ring to longer steps that land short.
    pub edge_clearance_m: f64,
    /// Largest height change of one step (candidate cell against the foot's current height),
    /// m. Default 0.2: one riser of the paper's stairs (0.135 m, 0.15 m) but never two at once.
    pub max_step_height_m: f64,
    /// When the search region holds no usable cell (the nominal foothold lies over a gap
    /// between stepping stones, say), it is widened to [`Self::search_radius_max_m`] (if friction
    /// shrank it) and then by [`Self::widen_factor`] up to this many times before the leg is
    /// refused. Default 2.
    pub widen_steps: usize,
    /// Growth of the search radius per widening. Default 1.5 (so 0.10 m becomes 0.15, then
    /// 0.225 m at most; the kinematic term still bounds what is reachable).
    pub widen_factor: f64,
}

impl Default for FootstepConfig {
    fn default() -> Self {
        FootstepConfig {
            w_frict: 10.0,
            w_kin: 10.0,
            w_dist: 1.0,
            w_edge: 1.0,
            search_radius_max_m: 0.10,
            search_radius_min_m: 0.04,
            mu_ref: 0.8,
            edge_distance_ref_m: 0.06,
            max_slope_rad: 0.35,
            comfortable_extension: 0.85,
            friction_aware: true,
            min_edge_distance_m: 0.0,
            edge_clearance_m: 0.0,
            max_step_height_m: 0.2,
            widen_steps: 2,
            widen_factor: 1.5,
        }
    }
}

impl FootstepConfig {
    /// The search radius at friction `mu`, m.
    pub fn search_radius_m(&self, mu: f64) -> f64 {
        if !self.friction_aware {
            return self.search_radius_max_m;
        }
        let t = if mu.is_finite() && self.mu_ref > 0.0 {
            (mu / self.mu_ref).clamp(0.0, 1.0)
        } else {
            0.0
        };
        self.search_radius_min_m + (self.search_radius_max_m - self.search_radius_min_m) * t
    }
}

/// One scored cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    /// Cell centre at the cell's height, world frame, m.
    pub position_in_world: Vector3<f64>,
    /// Weighted score.
    pub score: f64,
    /// Distance from the cell to the nearest unsafe cell, m.
    pub distance_to_edge_m: f64,
}

/// Why no foothold was chosen: the leg is not lifted.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum NoFoothold {
    /// The nominal foothold is off the height map.
    #[error("the nominal foothold is off the height map")]
    OffMap,
    /// No safe cell (plane interior, standable slope) in the search region.
    #[error("no safe cell in the search region")]
    NoSafeCell,
    /// Safe cells exist but none is reachable from the planned body pose.
    #[error("no safe cell is reachable from the planned body pose")]
    Unreachable,
}

/// What the planner needs to choose one leg's foothold.
#[derive(Clone, Copy, Debug)]
pub struct FootstepQuery<'a> {
    /// The perception output (height map, normals, safe cells, distance to edges).
    pub terrain: &'a TerrainOutput,
    /// The leg's kinematics.
    pub leg: &'a LegKinematics,
    /// The body pose the foot must be reachable from (the planned pose at touchdown).
    pub world_from_body: &'a Isometry3<f64>,
    /// The nominal foothold's x, y, world frame, m.
    pub nominal_xy_in_world: [f64; 2],
    /// Height of the ground under the foot now (where it lifts off), world z, m.
    pub lift_off_z_m: f64,
    /// Ground friction coefficient.
    pub mu: f64,
}

/// Picks the best foothold for `query`; every scored candidate is written to `candidates`
/// (cleared first; reuse the vector across calls). The search region starts at
/// [`FootstepConfig::search_radius_m`] and widens (see [`FootstepConfig::widen_steps`]) while
/// it holds no safe, reachable cell; the error is that of the widest region.
pub fn plan_foothold(
    config: &FootstepConfig,
    query: &FootstepQuery<'_>,
    candidates: &mut Vec<Candidate>,
) -> Result<Candidate, NoFoothold> {
    let mut radius = config.search_radius_m(query.mu);
    let growth = if config.widen_factor.is_finite() {
        config.widen_factor.max(1.0)
    } else {
        1.0
    };
    let mut result = plan_foothold_within(config, query, radius, candidates);
    // Friction shrinks the first region only: a leg that finds nothing there searches the
    // full region next, then widens from it.
    if radius < config.search_radius_max_m && result.is_err() {
        radius = config.search_radius_max_m;
        result = plan_foothold_within(config, query, radius, candidates);
    }
    let mut widenings = 0;
    while matches!(
        result,
        Err(NoFoothold::NoSafeCell | NoFoothold::Unreachable)
    ) && widenings < config.widen_steps
        && growth > 1.0
    {
        radius *= growth;
        widenings += 1;
        result = plan_foothold_within(config, query, radius, candidates);
    }
    result
}

/// [`plan_foothold`] within one search radius, m: the best-scoring reachable cell clear of
/// edges (see [`FootstepConfig::edge_clearance_m`]), else the best-scoring reachable rim cell.
fn plan_foothold_within(
    config: &FootstepConfig,
    query: &FootstepQuery<'_>,
    radius: f64,
    candidates: &mut Vec<Candidate>,
) -> Result<Candidate, NoFoothold> {
    let min_edge_distance_m = config.min_edge_distance_m;
    candidates.clear();
    let terrain = query.terrain;
    let g = &terrain.geometry;
    let [nx, ny] = terrain
        .world_from_grid
        .grid_from_world_xy(query.nominal_xy_in_world);
    if g.cell_at(nx, ny).is_none() {
        return Err(NoFoothold::OffMap);
    }
    let res = g.resolution_m;
    let (half_x, half_y) = (0.5 * g.length_x_m(), 0.5 * g.length_y_m());
    let range = |centre: f64, half: f64, n: usize| {
        let lo = ((centre - radius + half) / res).floor().max(0.0);
        let hi = ((centre + radius + half) / res).floor().min(n as f64 - 1.0);
        if lo <= hi {
            lo as usize..hi as usize + 1
        } else {
            0..0
        }
    };
    let body_from_world = query.world_from_body.inverse();
    let hip = query.leg.hip_in_body();
    let reach = query.leg.max_reach_m().max(1e-6);
    let cos_max_slope = config.max_slope_rad.cos();
    let mut any_safe = false;
    for row in range(nx, half_x, g.rows) {
        for col in range(ny, half_y, g.cols) {
            let [x, y] = g.cell_centre_m(row, col);
            let d = (x - nx).hypot(y - ny);
            let i = g.index(row, col);
            if d > radius
                || !terrain.safe[i]
                || !terrain.valid[i]
                || f64::from(terrain.distance_to_edge_m[i]) < min_edge_distance_m
            {
                continue;
            }
            let [_, _, nz] = terrain.normals[i];
            let nz = f64::from(nz);
            if !(nz.is_finite() && nz >= cos_max_slope) {
                continue;
            }
            let tan_tilt = (1.0 - nz * nz).max(0.0).sqrt() / nz;
            let c_frict = if config.friction_aware {
                if tan_tilt >= query.mu {
                    continue; // outside the friction cone: the foot would slide
                }
                1.0 - tan_tilt / query.mu
            } else {
                1.0
            };
            any_safe = true;
            let height_m = f64::from(terrain.heights_m[i]);
            if (height_m - query.lift_off_z_m).abs() > config.max_step_height_m {
                continue;
            }
            let [wx, wy] = terrain.world_from_grid.world_from_grid_xy([x, y]);
            let position_in_world = Vector3::new(wx, wy, height_m);
            let foot_in_body = body_from_world * Point3::from(position_in_world);
            let extension = (foot_in_body.coords - hip).norm() / reach;
            if !extension.is_finite() || extension >= 1.0 {
                continue;
            }
            let comfortable = config.comfortable_extension;
            let c_kin = (1.0 - (extension - comfortable).max(0.0) / (1.0 - comfortable)).max(0.0);
            let c_dist = 1.0 - d / radius.max(1e-9);
            let c_edge = (f64::from(terrain.distance_to_edge_m[i])
                / config.edge_distance_ref_m.max(1e-9))
            .clamp(0.0, 1.0);
            let score = config.w_frict * c_frict
                + config.w_kin * c_kin
                + config.w_dist * c_dist
                + config.w_edge * c_edge;
            candidates.push(Candidate {
                position_in_world,
                score,
                distance_to_edge_m: f64::from(terrain.distance_to_edge_m[i]),
            });
        }
    }
    if !any_safe {
        return Err(NoFoothold::NoSafeCell);
    }
    // Best first; the winner must pass inverse kinematics (checked in score order, at most a
    // few times: the kinematic term already ranks unreachable cells last).
    let ik = IkConfig {
        global_search: false,
        ..IkConfig::default()
    };
    let mut order: [usize; 8] = [usize::MAX; 8];
    for (slot, best) in order
        .iter_mut()
        .zip(top_k(candidates, config.edge_clearance_m))
    {
        *slot = best;
    }
    for &i in order.iter().filter(|&&i| i != usize::MAX) {
        let candidate = candidates[i];
        let foot_in_body = body_from_world * Point3::from(candidate.position_in_world);
        if query.leg.reachability(&foot_in_body.coords, &ik).reachable {
            return Ok(candidate);
        }
    }
    Err(NoFoothold::Unreachable)
}

/// Indices of up to 8 best candidates, best first, without sorting the whole list: cells at
/// least `clearance_m` from an edge before the others, each group by score.
fn top_k(candidates: &[Candidate], clearance_m: f64) -> impl Iterator<Item = usize> {
    // Scores lie in [0, sum of weights]; the offset puts every clear cell above every rim.
    let rank = |c: &Candidate| {
        c.score
            + if clearance_m > 0.0 && c.distance_to_edge_m >= clearance_m {
                1e6
            } else {
                0.0
            }
    };
    let mut best: [(f64, usize); 8] = [(f64::NEG_INFINITY, usize::MAX); 8];
    for (i, c) in candidates.iter().enumerate() {
        let r = rank(c);
        if r > best[7].0 {
            best[7] = (r, i);
            best.sort_by(|a, b| b.0.total_cmp(&a.0));
        }
    }
    best.into_iter()
        .filter(|(_, i)| *i != usize::MAX)
        .map(|(_, i)| i)
}

#[cfg(test)]
mod tests {
    use nalgebra::{Isometry3, Translation3};

    use super::*;
    use crate::kinematics::QuadrupedModel;
    use crate::perception::{PerceptionConfig, TerrainPerception, synthetic};

    /// Stairs II (tread 0.20 m, riser 0.15 m) seen from a body 0.35 m above the first tread.
    fn stairs_ii_map() -> TerrainPerception {
        let config = synthetic::CloudConfig {
            points: 40_000,
            ..synthetic::CloudConfig::default()
        };
        let (points, body_from_sensor, world_from_body) =
            synthetic::scene(&synthetic::Terrain::stairs_ii(0.1), 0.35, &config);
        let mut perception = TerrainPerception::new(PerceptionConfig::default()).expect("config");
        perception
            .update(&points, &body_from_sensor, &world_from_body)
            .expect("update");
        perception
    }

    #[test]
    fn the_footstep_planner_never_picks_an_edge_cell_on_stairs_ii() {
        let perception = stairs_ii_map();
        let terrain = perception.output();
        let model = QuadrupedModel::canine().expect("canine");
        let g = &terrain.geometry;
        let mut candidates = Vec::new();
        let mut chosen = 0;
        // Nominal footholds on a 2 cm lattice over the front half of the map, nosings included.
        for ix in 0..20 {
            for iy in -10..=10 {
                let nominal = [0.05 + ix as f64 * 0.02, iy as f64 * 0.02];
                let leg = if iy >= 0 {
                    model.leg(foothold_protocol::Leg::LF)
                } else {
                    model.leg(foothold_protocol::Leg::RF)
                };
                let body = Isometry3::from_parts(
                    Translation3::new(nominal[0] - 0.22, 0.0, 0.35),
                    nalgebra::UnitQuaternion::identity(),
                );
                // The foot lifts off the tread under its nominal foothold (or the ground).
                let [gx, gy] = terrain.world_from_grid.grid_from_world_xy(nominal);
                let lift_off_z_m = g
                    .cell_at(gx, gy)
                    .map(|(r, c)| g.index(r, c))
                    .filter(|&i| terrain.valid[i])
                    .map_or(0.0, |i| f64::from(terrain.heights_m[i]));
                let query = FootstepQuery {
                    terrain,
                    leg,
                    world_from_body: &body,
                    nominal_xy_in_world: nominal,
                    lift_off_z_m,
                    mu: 0.8,
                };
                if let Ok(foothold) =
                    plan_foothold(&FootstepConfig::default(), &query, &mut candidates)
                {
                    chosen += 1;
                    let p = foothold.position_in_world;
                    let [gx, gy] = terrain.world_from_grid.grid_from_world_xy([p.x, p.y]);
                    let (row, col) = g.cell_at(gx, gy).expect("on the map");
                    let i = g.index(row, col);
                    assert!(
                        terrain.safe[i] && !terrain.edge[i],
                        "edge cell chosen at {p:?}"
                    );
                    assert!(terrain.distance_to_edge_m[i] > 0.0);
                }
            }
        }
        // Most nominal points have a safe tread within the 10 cm search radius.
        assert!(chosen > 200, "only {chosen} footholds found");
    }

    /// Over Stairs II at mu 0.2, for nominal footholds on a 2 cm lattice: how many chosen cells
    /// lie within `clearance_m` of an edge while the region held a reachable cell at least that
    /// far, and how many footholds were chosen.
    fn rims_chosen_beside_clear_cells(config: &FootstepConfig, clearance_m: f64) -> (usize, usize) {
        let perception = stairs_ii_map();
        let terrain = perception.output();
        let model = QuadrupedModel::canine().expect("canine");
        let leg = model.leg(foothold_protocol::Leg::LF);
        let mut candidates = Vec::new();
        let (mut rims, mut chosen) = (0, 0);
        for ix in 0..20 {
            for iy in 0..=10 {
                let nominal = [0.05 + ix as f64 * 0.02, iy as f64 * 0.02];
                let body = Isometry3::from_parts(
                    Translation3::new(nominal[0] - 0.22, 0.0, 0.35),
                    nalgebra::UnitQuaternion::identity(),
                );
                let query = FootstepQuery {
                    terrain,
                    leg,
                    world_from_body: &body,
                    nominal_xy_in_world: nominal,
                    lift_off_z_m: 0.0,
                    mu: 0.2,
                };
                if let Ok(foothold) = plan_foothold(config, &query, &mut candidates) {
                    chosen += 1;
                    let ik = IkConfig {
                        global_search: false,
                        ..IkConfig::default()
                    };
                    let clear_exists = candidates.iter().any(|c| {
                        let foot_in_body = body.inverse() * Point3::from(c.position_in_world);
                        c.distance_to_edge_m >= clearance_m
                            && leg.reachability(&foot_in_body.coords, &ik).reachable
                    });
                    if clear_exists && foothold.distance_to_edge_m < clearance_m {
                        rims += 1;
                    }
                }
            }
        }
        (rims, chosen)
    }

    #[test]
    fn a_cell_clear_of_edges_is_chosen_over_a_rim_in_the_same_region() {
        let config = FootstepConfig {
            edge_clearance_m: 0.045,
            ..FootstepConfig::default()
        };
        let (rims, chosen) = rims_chosen_beside_clear_cells(&config, config.edge_clearance_m);
        assert!(chosen > 100, "only {chosen} footholds");
        assert_eq!(
            rims, 0,
            "{rims} of {chosen} footholds on a rim beside a clear cell"
        );
        // Without the preference the score alone often picks the rim.
        let score_only = FootstepConfig {
            edge_clearance_m: 0.0,
            ..config.clone()
        };
        let (rims, _) = rims_chosen_beside_clear_cells(&score_only, config.edge_clearance_m);
        assert!(rims > 10, "only {rims} rims without the preference");
    }

    #[test]
    fn low_friction_shrinks_the_search_region_and_the_baseline_ignores_it() {
        let config = FootstepConfig::default();
        assert!(config.search_radius_m(0.2) < config.search_radius_m(0.8));
        assert_eq!(config.search_radius_m(0.8), config.search_radius_max_m);
        let baseline = FootstepConfig {
            friction_aware: false,
            ..config
        };
        assert_eq!(baseline.search_radius_m(0.1), baseline.search_radius_max_m);
    }
}
