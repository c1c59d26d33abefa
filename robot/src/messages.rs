//! Perception output as wire messages (plain data conversion; no I/O).

use foothold_protocol::{
    Header, HeightMap, PlanarRegion, PlanarRegions, Pose2, StairPhase, StairState, frames,
};

use crate::perception::{self, TerrainOutput};

fn grid_pose(output: &TerrainOutput) -> Pose2 {
    Pose2 {
        x_m: output.world_from_grid.x_m,
        y_m: output.world_from_grid.y_m,
        yaw_rad: output.world_from_grid.yaw_rad,
    }
}

/// The stair phase on the wire.
pub fn stair_phase(state: perception::StairState) -> StairPhase {
    match state {
        perception::StairState::OnGround => StairPhase::OnGround,
        perception::StairState::StartStairs => StairPhase::StartStairs,
        perception::StairState::OnStairs => StairPhase::OnStairs,
        perception::StairState::EndStairs => StairPhase::EndStairs,
    }
}

/// The height map message of `output`. Invalid cells carry height 0 on the wire (the mask says
/// they are invalid), so the message has no NaN.
pub fn height_map(output: &TerrainOutput, header: &Header) -> HeightMap {
    let g = &output.geometry;
    HeightMap {
        header: Header {
            frame_id: frames::GRID.to_owned(),
            ..header.clone()
        },
        world_from_grid: grid_pose(output),
        resolution_m: g.resolution_m as f32,
        rows: g.rows as u32,
        cols: g.cols as u32,
        heights_m: output
            .heights_m
            .iter()
            .zip(&output.valid)
            .map(|(h, v)| if *v { *h } else { 0.0 })
            .collect(),
        valid: output.valid.clone(),
        normals: output.normals.clone(),
        plane_ids: output.plane_id.clone(),
        safe: output.safe.clone(),
        edge: output.edge.clone(),
        distance_to_edge_m: output.distance_to_edge_m.clone(),
    }
}

/// The planar regions of `output`, boundaries as cell centres in the grid frame.
pub fn planar_regions(output: &TerrainOutput, header: &Header) -> PlanarRegions {
    let g = &output.geometry;
    let regions = output
        .regions
        .iter()
        .map(|region| PlanarRegion {
            id: region.id,
            normal: region.normal,
            centroid_m: region.centroid_m,
            cell_count: region.cell_count,
            area_m2: region.area_m2,
            boundary_m: output
                .region_boundary(region)
                .iter()
                .map(|&cell| {
                    let (row, col) = g.row_col(cell as usize);
                    let [x, y] = g.cell_centre_m(row, col);
                    [x as f32, y as f32, output.heights_m[cell as usize]]
                })
                .collect(),
        })
        .collect();
    PlanarRegions {
        header: Header {
            frame_id: frames::GRID.to_owned(),
            ..header.clone()
        },
        world_from_grid: grid_pose(output),
        regions,
    }
}

/// The stair state of `output`.
pub fn stair_state(output: &TerrainOutput, header: &Header) -> StairState {
    let front = output.candidates[0].saturating_add(output.candidates[1]);
    let rear = output.candidates[2].saturating_add(output.candidates[3]);
    StairState {
        header: Header {
            frame_id: frames::GRID.to_owned(),
            ..header.clone()
        },
        phase: stair_phase(output.stair_state),
        tread_m: output.stairs.map(|s| s.tread_m as f32),
        riser_m: output.stairs.map(|s| s.riser_m as f32),
        angle_rad: output.stairs.map(|s| s.angle_rad as f32),
        front_candidates: front,
        rear_candidates: rear,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::{PerceptionConfig, TerrainPerception, synthetic};

    #[test]
    fn messages_of_a_stairs_map_are_consistent_and_nan_free() {
        let mut perception = TerrainPerception::new(PerceptionConfig::default()).expect("config");
        let (points, body_from_sensor, world_from_body) = synthetic::scene(
            &synthetic::Terrain::stairs_ii(0.2),
            0.35,
            &synthetic::CloudConfig::default(),
        );
        let output = perception
            .update(&points, &body_from_sensor, &world_from_body)
            .expect("updates");
        let header = Header::default();
        let map = height_map(output, &header);
        assert!(map.is_consistent());
        assert!(map.heights_m.iter().all(|h| h.is_finite()));
        let planes = planar_regions(output, &header);
        assert_eq!(planes.regions.len(), output.regions.len());
        let stairs = stair_state(output, &header);
        assert_eq!(stairs.riser_m.is_some(), output.stairs.is_some());
    }
}
