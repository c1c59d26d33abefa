//! Map memory: cells the current cloud does not cover keep the height they had in the previous
//! map, looked up at the same world position (the grid moves and turns with the body).
//!
//! A forward-looking depth sensor never sees the ground under the rear legs; without memory the
//! rear half of a robot-centric map would always be empty and the hind feet would have no
//! footholds. Carried cells are the previous map's median-filtered heights, so the memory is as
//! clean as the map it came from; cells the sensor sees again are overwritten by fresh data.

use super::heightmap::{EMPTY_CELL, GridGeometry, GridPose};

/// Fills empty cells of `highest_z` (this update's binning, grid `now`) from the previous map
/// (`previous_heights_m`, `previous_valid` on grid `before`). Returns the cells filled.
pub fn carry_over(
    geometry: &GridGeometry,
    before: &GridPose,
    now: &GridPose,
    previous_heights_m: &[f32],
    previous_valid: &[bool],
    highest_z: &mut [f32],
) -> usize {
    let mut filled = 0;
    for row in 0..geometry.rows {
        for col in 0..geometry.cols {
            let i = geometry.index(row, col);
            if highest_z[i] != EMPTY_CELL {
                continue;
            }
            let world = now.world_from_grid_xy(geometry.cell_centre_m(row, col));
            let [x, y] = before.grid_from_world_xy(world);
            if let Some((r, c)) = geometry.cell_at(x, y) {
                let j = geometry.index(r, c);
                if previous_valid[j] && previous_heights_m[j].is_finite() {
                    highest_z[i] = previous_heights_m[j];
                    filled += 1;
                }
            }
        }
    }
    filled
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cell_seen_before_keeps_its_height_after_the_robot_moves() {
        let g = GridGeometry::from_lengths(0.3, 0.3, 0.03);
        let n = g.cells();
        let before = GridPose::default();
        let mut previous = vec![f32::NAN; n];
        let mut valid = vec![false; n];
        // A 0.15 m high cell at world (0.06, 0.0).
        let (r, c) = g.cell_at(0.06, 0.0).expect("on the map");
        previous[g.index(r, c)] = 0.15;
        valid[g.index(r, c)] = true;
        // The robot moves 3 cells forward: the cell is now at grid x = -0.03.
        let now = GridPose {
            x_m: 0.09,
            y_m: 0.0,
            yaw_rad: 0.0,
        };
        let mut z = vec![EMPTY_CELL; n];
        assert_eq!(carry_over(&g, &before, &now, &previous, &valid, &mut z), 1);
        let (r2, c2) = g.cell_at(-0.03, 0.0).expect("on the map");
        assert_eq!(z[g.index(r2, c2)], 0.15);
    }

    /// The whole pipeline: Stairs II seen once, then 20 updates with no points while the body
    /// creeps forward 1.3 cm per update (not a whole cell) and turns a little. Every cell is then
    /// memory; each must hold exactly the height the first map had at its world position, so the
    /// nosings stay where they were (resampling to the nearest cell of a grid that follows the
    /// body continuously moved them by cells).
    #[test]
    fn memory_keeps_the_stair_edges_in_place_while_the_body_creeps_and_turns() {
        use crate::perception::synthetic::{self, CloudConfig, Terrain};
        use crate::perception::{PerceptionConfig, TerrainPerception};

        let terrain = Terrain::stairs_ii(0.12);
        let config = CloudConfig {
            points: 60_000,
            ..CloudConfig::default()
        };
        let (points, body_from_sensor, start) = synthetic::scene(&terrain, 0.35, &config);
        let mut perception = TerrainPerception::new(PerceptionConfig::default()).expect("config");
        let first = perception
            .update(&points, &body_from_sensor, &start)
            .expect("update")
            .clone();
        for k in 1..=20 {
            let turn = nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.0, 0.002 * k as f64);
            let world_from_body = nalgebra::Isometry3::from_parts(
                nalgebra::Translation3::new(
                    0.013 * k as f64,
                    0.004 * k as f64,
                    start.translation.z,
                ),
                turn,
            );
            perception
                .update(&[], &body_from_sensor, &world_from_body)
                .expect("update");
        }
        let last = perception.output();
        let g = &last.geometry;
        let mut compared = 0;
        for i in 0..g.cells() {
            if !last.valid[i] {
                continue;
            }
            let (row, col) = g.row_col(i);
            let world = last
                .world_from_grid
                .world_from_grid_xy(g.cell_centre_m(row, col));
            let [x, y] = first.world_from_grid.grid_from_world_xy(world);
            let (r0, c0) = g
                .cell_at(x, y)
                .expect("carried cells were on the first map");
            let j = g.index(r0, c0);
            assert!(first.valid[j]);
            assert_eq!(last.heights_m[i], first.heights_m[j], "cell {row}, {col}");
            compared += 1;
        }
        // The body moved 0.27 m: the rest of the first map is still on this one.
        assert!(compared > g.cells() / 2, "only {compared} cells compared");
    }
}
