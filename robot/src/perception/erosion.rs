//! Safe footholds: binary erosion of each plane's occupancy with a 3x3 cross kernel, and the
//! distance from every cell to the nearest cell that is not safe.
//!
//! A plane cell is safe when its four edge-neighbours are on the map and in the same plane;
//! otherwise it is an edge cell (stair nosings, stone rims, gap rims, the map border, whose far
//! side is unknown). The distance field is a two-pass chamfer transform with steps 1 and sqrt(2)
//! cells (within 8 % of Euclidean), in metres between cell centres; 0 on cells that are not safe.

use std::f32::consts::SQRT_2;

use super::heightmap::GridGeometry;
use super::segmentation::NO_PLANE;

/// Marks `safe` (eroded plane cells) and `edge` (plane cells removed by the erosion); returns the
/// number of safe cells.
pub fn erode_planes(
    geometry: &GridGeometry,
    plane_id: &[u32],
    safe: &mut [bool],
    edge: &mut [bool],
) -> usize {
    let (rows, cols) = (geometry.rows, geometry.cols);
    let mut count = 0;
    for row in 0..rows {
        for col in 0..cols {
            let i = row * cols + col;
            let id = plane_id[i];
            let inside = id != NO_PLANE
                && row > 0
                && row + 1 < rows
                && col > 0
                && col + 1 < cols
                && plane_id[i - cols] == id
                && plane_id[i + cols] == id
                && plane_id[i - 1] == id
                && plane_id[i + 1] == id;
            safe[i] = inside;
            edge[i] = id != NO_PLANE && !inside;
            count += usize::from(inside);
        }
    }
    count
}

/// Fills `distance_m` with each cell's chamfer distance to the nearest cell that is not safe, m.
/// With no unsafe cell at all (impossible after [`erode_planes`], whose border ring is unsafe) the
/// distances would stay `f32::INFINITY`.
pub fn distance_to_edge(geometry: &GridGeometry, safe: &[bool], distance_m: &mut [f32]) {
    let (rows, cols) = (geometry.rows, geometry.cols);
    for (d, &s) in distance_m.iter_mut().zip(safe) {
        *d = if s { f32::INFINITY } else { 0.0 };
    }
    // Forward pass: neighbours above-left, above, above-right, left.
    for row in 0..rows {
        for col in 0..cols {
            let i = row * cols + col;
            let mut d = distance_m[i];
            if d == 0.0 {
                continue;
            }
            if col > 0 {
                d = d.min(distance_m[i - 1] + 1.0);
            }
            if row > 0 {
                d = d.min(distance_m[i - cols] + 1.0);
                if col > 0 {
                    d = d.min(distance_m[i - cols - 1] + SQRT_2);
                }
                if col + 1 < cols {
                    d = d.min(distance_m[i - cols + 1] + SQRT_2);
                }
            }
            distance_m[i] = d;
        }
    }
    // Backward pass: neighbours below-right, below, below-left, right.
    let res = geometry.resolution_m as f32;
    for row in (0..rows).rev() {
        for col in (0..cols).rev() {
            let i = row * cols + col;
            let mut d = distance_m[i];
            if d != 0.0 {
                if col + 1 < cols {
                    d = d.min(distance_m[i + 1] + 1.0);
                }
                if row + 1 < rows {
                    d = d.min(distance_m[i + cols] + 1.0);
                    if col + 1 < cols {
                        d = d.min(distance_m[i + cols + 1] + SQRT_2);
                    }
                    if col > 0 {
                        d = d.min(distance_m[i + cols - 1] + SQRT_2);
                    }
                }
                distance_m[i] = d;
            }
        }
    }
    // Distances are in cells until here (the backward pass reads finished cells), now metres.
    for d in distance_m.iter_mut() {
        *d *= res;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erosion_removes_exactly_the_outer_ring_of_a_block() {
        let g = GridGeometry::from_lengths(0.3, 0.3, 0.03);
        let mut id = vec![NO_PLANE; g.cells()];
        for r in 2..8 {
            for c in 3..7 {
                id[g.index(r, c)] = 1;
            }
        }
        let mut safe = vec![false; g.cells()];
        let mut edge = vec![false; g.cells()];
        assert_eq!(erode_planes(&g, &id, &mut safe, &mut edge), 4 * 2);
        for r in 0..g.rows {
            for c in 0..g.cols {
                let i = g.index(r, c);
                assert_eq!(safe[i], (3..7).contains(&r) && (4..6).contains(&c));
                assert_eq!(edge[i], id[i] == 1 && !safe[i]);
            }
        }
    }

    #[test]
    fn two_planes_touching_erode_each_other() {
        let g = GridGeometry::from_lengths(0.3, 0.15, 0.03);
        let id: Vec<u32> = (0..g.cells())
            .map(|i| if g.row_col(i).0 < 5 { 1 } else { 2 })
            .collect();
        let mut safe = vec![false; g.cells()];
        let mut edge = vec![false; g.cells()];
        erode_planes(&g, &id, &mut safe, &mut edge);
        for c in 0..g.cols {
            assert!(edge[g.index(4, c)] && edge[g.index(5, c)]);
        }
    }

    #[test]
    fn distance_grows_by_one_cell_per_cell_from_the_edge() {
        let g = GridGeometry::from_lengths(0.33, 0.33, 0.03);
        let id = vec![1; g.cells()];
        let mut safe = vec![false; g.cells()];
        let mut edge = vec![false; g.cells()];
        erode_planes(&g, &id, &mut safe, &mut edge);
        let mut d = vec![0.0; g.cells()];
        distance_to_edge(&g, &safe, &mut d);
        // 11 x 11 map, ring 0 is the unsafe border: the centre (5, 5) is 5 cells from it.
        for k in 0..=5 {
            let expected = 0.03 * k as f32;
            assert!(
                (d[g.index(5, k)] - expected).abs() < 1e-6,
                "{k}: {}",
                d[g.index(5, k)]
            );
        }
        // Diagonal (2, 2) is 2 cells from ring 0 along the axes.
        assert!((d[g.index(2, 2)] - 0.06).abs() < 1e-6);
    }
}
