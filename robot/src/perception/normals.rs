//! Surface normals by PCA over each cell and its 8 neighbours, with a closed-form symmetric 3x3
//! eigen solve (no iteration, no allocation).
//!
//! Per valid cell with at least `min_neighbours` valid neighbours, the covariance of the valid
//! cell centres `(x, y, height)` of its 3x3 neighbourhood is accumulated from sums; the normal is
//! the eigenvector of the smallest eigenvalue, oriented so that its z is not negative. Normals are
//! in the grid frame. The curvature figure is the surface variation `lambda_min / trace` (0 on a
//! plane, at most 1/3 for isotropic scatter).

use std::f64::consts::TAU;

use nalgebra::{Matrix3, Vector3};

use super::heightmap::GridGeometry;

/// First and second moments of a set of 3D points, optionally weighted, accumulated without
/// storing the points.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Moments {
    /// Sum of the weights (the point count when unweighted).
    n: f64,
    /// Points added, whatever their weight.
    points: usize,
    sum: [f64; 3],
    // xx, yy, zz, xy, xz, yz
    sum_sq: [f64; 6],
}

impl Moments {
    /// Adds one point.
    #[inline]
    pub fn add(&mut self, p: [f64; 3]) {
        self.add_weighted(p, 1.0);
    }

    /// Adds one point with weight `w` (> 0; e.g. the number of samples a cell height averages,
    /// which makes the fit the least-squares fit to those samples).
    #[inline]
    pub fn add_weighted(&mut self, p: [f64; 3], w: f64) {
        let [x, y, z] = p;
        let (wx, wy, wz) = (w * x, w * y, w * z);
        self.n += w;
        self.points += 1;
        self.sum[0] += wx;
        self.sum[1] += wy;
        self.sum[2] += wz;
        self.sum_sq[0] += wx * x;
        self.sum_sq[1] += wy * y;
        self.sum_sq[2] += wz * z;
        self.sum_sq[3] += wx * y;
        self.sum_sq[4] += wx * z;
        self.sum_sq[5] += wy * z;
    }

    /// Number of points added.
    pub fn count(&self) -> usize {
        self.points
    }

    /// Mean of the points, or `None` when empty.
    pub fn mean(&self) -> Option<[f64; 3]> {
        (self.n > 0.0).then(|| self.sum.map(|s| s / self.n))
    }

    /// Population covariance, or `None` when empty.
    pub fn covariance(&self) -> Option<Matrix3<f64>> {
        let [mx, my, mz] = self.mean()?;
        let inv_n = 1.0 / self.n;
        let s = &self.sum_sq;
        let xx = s[0] * inv_n - mx * mx;
        let yy = s[1] * inv_n - my * my;
        let zz = s[2] * inv_n - mz * mz;
        let xy = s[3] * inv_n - mx * my;
        let xz = s[4] * inv_n - mx * mz;
        let yz = s[5] * inv_n - my * mz;
        Some(Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz))
    }
}

/// A PCA normal and its planarity figure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PcaNormal {
    /// Unit normal, z >= 0.
    pub normal: Vector3<f64>,
    /// Surface variation `lambda_min / trace`, in [0, 1/3].
    pub curvature: f64,
}

/// Smallest eigenvalue and its unit eigenvector of a symmetric 3x3 matrix (only the upper triangle
/// is read), by the trigonometric eigenvalue formula and a cross product of two rows of
/// `A - lambda I`. `None` when the smallest eigenvalue is not separated from the middle one (no
/// unique direction, e.g. isotropic or collinear points) or the input is not finite.
pub fn smallest_eigenpair(a: &Matrix3<f64>) -> Option<(f64, Vector3<f64>)> {
    let (a00, a11, a22) = (a[(0, 0)], a[(1, 1)], a[(2, 2)]);
    let (a01, a02, a12) = (a[(0, 1)], a[(0, 2)], a[(1, 2)]);
    let q = (a00 + a11 + a22) / 3.0;
    let (b00, b11, b22) = (a00 - q, a11 - q, a22 - q);
    let off = a01 * a01 + a02 * a02 + a12 * a12;
    let p2 = b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * off;
    // Written so that NaN fails too.
    if !(p2 > 1e-300 && p2.is_finite()) {
        return None;
    }
    let p = (p2 / 6.0).sqrt();
    let det_b = b00 * (b11 * b22 - a12 * a12) - a01 * (a01 * b22 - a12 * a02)
        + a02 * (a01 * a12 - b11 * a02);
    let r = (det_b / (2.0 * p * p * p)).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let lambda_min = q + 2.0 * p * (phi + TAU / 3.0).cos();

    let r0 = Vector3::new(a00 - lambda_min, a01, a02);
    let r1 = Vector3::new(a01, a11 - lambda_min, a12);
    let r2 = Vector3::new(a02, a12, a22 - lambda_min);
    let candidates = [r0.cross(&r1), r0.cross(&r2), r1.cross(&r2)];
    let mut best = candidates[0];
    let mut best_sq = best.norm_squared();
    for c in &candidates[1..] {
        let sq = c.norm_squared();
        if sq > best_sq {
            best = *c;
            best_sq = sq;
        }
    }
    // |cross| ~ (l_max - l_min)(l_mid - l_min); demand l_mid - l_min > 1e-6 of the spread p.
    if best_sq.is_nan() || best_sq <= 1e-12 * p2 * p2 {
        return None;
    }
    Some((lambda_min, best / best_sq.sqrt()))
}

/// PCA normal of accumulated points; `None` for fewer than 3 points or no unique normal.
pub fn pca_normal(moments: &Moments) -> Option<PcaNormal> {
    if moments.count() < 3 {
        return None;
    }
    let cov = moments.covariance()?;
    let (lambda_min, mut normal) = smallest_eigenpair(&cov)?;
    if normal.z < 0.0 {
        normal = -normal;
    }
    let trace = cov.trace();
    let curvature = if trace > 0.0 {
        (lambda_min / trace).clamp(0.0, 1.0)
    } else {
        0.0
    };
    Some(PcaNormal { normal, curvature })
}

/// A PCA normal in f32, as stored per cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellNormal {
    /// Unit normal, z > 0.
    pub normal: [f32; 3],
    /// Surface variation `lambda_min / trace`.
    pub curvature: f32,
}

/// PCA normal of a full 3x3 window of heights (row-major, rows along x, cell edge `res`), in
/// closed form. The same covariance as [`pca_normal`] of the nine points, but the x, y part is
/// the constant `a I` (`a = 2/3 res^2`, no x-y term), so with `b`, `c` the x-z and y-z
/// covariances and `d` the z variance the matrix is `[[a, 0, b], [0, a, c], [b, c, d]]`. Its
/// eigenvector `(-c, b, 0)` has eigenvalue `a`; the other two lie in the plane of `(b, c, 0)`
/// and z, where the matrix is `[[a, r], [r, d]]` with `r = |(b, c)|`, so
/// `lambda_min = (a + d) / 2 - sqrt(((d - a) / 2)^2 + r^2) <= a` and its eigenvector is
/// `(-b, -c, a - lambda_min)`. One square root, no trigonometry. `None` when `lambda_min` is
/// not separated from `a` (no unique normal: a window steeper than ~45 degrees in every
/// direction at once cannot be a 3x3 of heights, so this only happens on degenerate input).
#[inline]
pub fn full_window_normal(res: f64, heights_m: [f32; 9]) -> Option<CellNormal> {
    // f32 throughout: heights relative to the centre cell are at most a riser (~0.3 m), and the
    // rounding of the covariance (~1e-7 of `a`) moves the normal by ~1e-7 rad.
    let res = res as f32;
    let own = heights_m[4];
    let z = heights_m.map(|h| h - own);
    let sum: f32 = z.iter().sum();
    let sum_sq: f32 = z.iter().map(|v| v * v).sum();
    // Row offsets -1, 0, 1 along x; column offsets along y.
    let sum_xz = res * ((z[6] + z[7] + z[8]) - (z[0] + z[1] + z[2]));
    let sum_yz = res * ((z[2] + z[5] + z[8]) - (z[0] + z[3] + z[6]));
    let mean_z = sum / 9.0;
    let a = 6.0 * res * res / 9.0;
    let b = sum_xz / 9.0;
    let c = sum_yz / 9.0;
    let d = (sum_sq / 9.0 - mean_z * mean_z).max(0.0);
    let half_gap = 0.5 * (d - a);
    let lambda_min = 0.5 * (a + d) - (half_gap * half_gap + b * b + c * c).sqrt();
    let nz = a - lambda_min;
    let norm = (b * b + c * c + nz * nz).sqrt();
    // nz >= 0 always; demand it separated from 0 by more than rounding of the spread a + d.
    if !(nz > 1e-5 * (a + d) && norm.is_finite()) {
        return None;
    }
    let inv_norm = 1.0 / norm;
    Some(CellNormal {
        normal: [-b * inv_norm, -c * inv_norm, nz * inv_norm],
        curvature: (lambda_min / (2.0 * a + d)).clamp(0.0, 1.0),
    })
}

/// Output buffers of the normal stage, one entry per cell.
pub struct NormalField<'a> {
    /// Unit normal, grid frame; `[0, 0, 0]` where `has_normal` is false.
    pub normals: &'a mut [[f32; 3]],
    /// True where a normal was estimated.
    pub has_normal: &'a mut [bool],
    /// Surface variation per cell (see module docs); 0 where there is no normal.
    pub curvature: &'a mut [f32],
}

/// Estimates a normal for every valid cell with at least `min_neighbours` valid neighbours (of 8).
/// Returns the number of cells with a normal.
///
/// Interior cells whose whole 3x3 window is valid (almost all of them) take the closed form
/// [`full_window_normal`], reading three row slices through `windows(3)` (no per-cell index
/// arithmetic or bounds checks); the others accumulate [`Moments`] of their valid neighbours.
pub fn estimate_normals(
    geometry: &GridGeometry,
    heights_m: &[f32],
    valid: &[bool],
    min_neighbours: usize,
    out: NormalField<'_>,
) -> usize {
    let (rows, cols) = (geometry.rows, geometry.cols);
    let res = geometry.resolution_m;
    let NormalField {
        normals,
        has_normal,
        curvature,
    } = out;
    normals.fill([0.0; 3]);
    has_normal.fill(false);
    curvature.fill(0.0);
    let mut count = 0;
    let partial =
        |row: usize, col: usize, normals: &mut [[f32; 3]], has: &mut [bool], curv: &mut [f32]| {
            let i = row * cols + col;
            if let Some(pca) =
                partial_window_normal(geometry, heights_m, valid, (row, col), min_neighbours)
            {
                normals[i] = [
                    pca.normal.x as f32,
                    pca.normal.y as f32,
                    pca.normal.z as f32,
                ];
                has[i] = true;
                curv[i] = pca.curvature as f32;
                true
            } else {
                false
            }
        };
    for row in 0..rows {
        let interior_row = row > 0 && row + 1 < rows && cols >= 3;
        if !interior_row {
            for col in 0..cols {
                if valid[row * cols + col] {
                    count += usize::from(partial(row, col, normals, has_normal, curvature));
                }
            }
            continue;
        }
        let vu = &valid[(row - 1) * cols..row * cols];
        let vm = &valid[row * cols..(row + 1) * cols];
        let vd = &valid[(row + 1) * cols..(row + 2) * cols];
        let hu = &heights_m[(row - 1) * cols..row * cols];
        let hm = &heights_m[row * cols..(row + 1) * cols];
        let hd = &heights_m[(row + 1) * cols..(row + 2) * cols];
        // The border columns of an interior row.
        for col in [0, cols - 1] {
            if vm[col] {
                count += usize::from(partial(row, col, normals, has_normal, curvature));
            }
        }
        let windows = vu
            .windows(3)
            .zip(vm.windows(3))
            .zip(vd.windows(3))
            .zip(hu.windows(3).zip(hm.windows(3)).zip(hd.windows(3)));
        for (k, (((u, m), d), ((zu, zm), zd))) in windows.enumerate() {
            if !m[1] {
                continue;
            }
            let col = k + 1;
            let full = u[0] && u[1] && u[2] && m[0] && m[2] && d[0] && d[1] && d[2];
            if !full {
                count += usize::from(partial(row, col, normals, has_normal, curvature));
                continue;
            }
            let window = [
                zu[0], zu[1], zu[2], zm[0], zm[1], zm[2], zd[0], zd[1], zd[2],
            ];
            if let Some(pca) = full_window_normal(res, window) {
                let i = row * cols + col;
                normals[i] = pca.normal;
                has_normal[i] = true;
                curvature[i] = pca.curvature;
                count += 1;
            }
        }
    }
    count
}

/// PCA normal of cell `(row, col)` from its valid 3x3 neighbours (a window cut by the map
/// border or by cells without data); `None` with fewer than `min_neighbours` of them.
fn partial_window_normal(
    geometry: &GridGeometry,
    heights_m: &[f32],
    valid: &[bool],
    (row, col): (usize, usize),
    min_neighbours: usize,
) -> Option<PcaNormal> {
    let (rows, cols) = (geometry.rows, geometry.cols);
    let res = geometry.resolution_m;
    let (r0, r1) = (row.saturating_sub(1), (row + 1).min(rows - 1));
    let (c0, c1) = (col.saturating_sub(1), (col + 1).min(cols - 1));
    // Local coordinates about the centre cell keep the sums well conditioned.
    let own = f64::from(heights_m[row * cols + col]);
    let mut moments = Moments::default();
    for r in r0..=r1 {
        let dx = (r as f64 - row as f64) * res;
        for c in c0..=c1 {
            let j = r * cols + c;
            if valid[j] {
                let dy = (c as f64 - col as f64) * res;
                moments.add([dx, dy, f64::from(heights_m[j]) - own]);
            }
        }
    }
    if moments.count() < min_neighbours + 1 {
        return None;
    }
    pca_normal(&moments)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn angle_deg(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
        a.dot(b).clamp(-1.0, 1.0).acos().to_degrees()
    }

    proptest! {
        /// Any plane through the 3x3 cell centres (tilt up to 80 degrees, any azimuth, any offset,
        /// 3 cm or 2 cm cells) gives back its own normal: the covariance of exactly coplanar points
        /// has a zero eigenvalue whose eigenvector is the normal, so only rounding remains
        /// (1e-4 degrees: f64 rounding grows with the tilt, and far below anything that matters).
        #[test]
        fn pca_normal_of_any_plane_through_the_3x3_is_the_plane_normal(
            tilt in 0.0f64..80.0,
            azimuth in 0.0f64..360.0,
            offset in -2.0f64..2.0,
            res in prop_oneof![Just(0.03f64), Just(0.02f64)],
        ) {
            let (t, a) = (tilt.to_radians(), azimuth.to_radians());
            let n = Vector3::new(t.sin() * a.cos(), t.sin() * a.sin(), t.cos());
            let mut m = Moments::default();
            for dx in -1..=1 {
                for dy in -1..=1 {
                    let (x, y) = (f64::from(dx) * res, f64::from(dy) * res);
                    // n . p = offset  =>  z = (offset - nx x - ny y) / nz
                    m.add([x, y, (offset - n.x * x - n.y * y) / n.z]);
                }
            }
            let pca = pca_normal(&m).ok_or_else(|| TestCaseError::fail("no normal"))?;
            prop_assert!(angle_deg(&pca.normal, &n) < 1e-4, "angle {}", angle_deg(&pca.normal, &n));
            prop_assert!(pca.curvature < 1e-9);
        }

        /// The closed-form solve agrees with nalgebra's iterative `SymmetricEigen` on random
        /// positive semi-definite matrices with a separated smallest eigenvalue.
        #[test]
        fn closed_form_eigenpair_matches_nalgebra(
            entries in proptest::array::uniform9(-1.0f64..1.0),
        ) {
            let b = Matrix3::from_row_slice(&entries);
            let a = b * b.transpose();
            let eig = a.symmetric_eigen();
            let k = eig.eigenvalues.imin();
            let mut sorted = [eig.eigenvalues[0], eig.eigenvalues[1], eig.eigenvalues[2]];
            sorted.sort_by(f64::total_cmp);
            prop_assume!(sorted[1] - sorted[0] > 1e-3 * sorted[2].max(1e-9));
            let (lambda, v) = smallest_eigenpair(&a).ok_or_else(|| TestCaseError::fail("none"))?;
            prop_assert!((lambda - sorted[0]).abs() < 1e-9 * sorted[2].max(1.0));
            let reference = eig.eigenvectors.column(k).into_owned();
            prop_assert!(v.dot(&reference).abs() > 1.0 - 1e-6);
        }
    }

    proptest! {
        /// The closed form for full windows agrees with the PCA of the same nine points (tilts up
        /// to ~65 degrees, noise up to 1 cm, 2 or 3 cm cells).
        #[test]
        fn full_window_closed_form_matches_general_pca(
            slope in proptest::array::uniform2(-1.5f64..1.5),
            noise in proptest::array::uniform9(-0.01f64..0.01),
            offset in -2.0f64..2.0,
            res in prop_oneof![Just(0.03f64), Just(0.02f64)],
        ) {
            let offsets = |k: usize| ((k / 3) as f64 - 1.0, (k % 3) as f64 - 1.0);
            let heights: [f32; 9] = std::array::from_fn(|k| {
                let (dx, dy) = offsets(k);
                (offset + slope[0] * dx * res + slope[1] * dy * res + noise[k]) as f32
            });
            let mut m = Moments::default();
            for (k, h) in heights.iter().enumerate() {
                let (dx, dy) = offsets(k);
                m.add([dx * res, dy * res, f64::from(*h) - f64::from(heights[4])]);
            }
            // Reference: nalgebra's iterative solver on the general covariance (the trigonometric
            // solve of `pca_normal` itself loses ~0.01 degree on the steepest windows).
            let cov = m.covariance().ok_or_else(|| TestCaseError::fail("no covariance"))?;
            let eig = cov.symmetric_eigen();
            let k = eig.eigenvalues.imin();
            let reference = eig.eigenvectors.column(k).into_owned();
            let curvature = eig.eigenvalues[k] / cov.trace();
            let fast = full_window_normal(res, heights)
                .ok_or_else(|| TestCaseError::fail("no fast normal"))?;
            let n = Vector3::new(
                f64::from(fast.normal[0]),
                f64::from(fast.normal[1]),
                f64::from(fast.normal[2]),
            );
            // atan2 of sine and cosine: acos near 1 would turn the f32 rounding of the normal
            // (1e-8 in the cosine) into 0.01 degree.
            let angle = n.cross(&reference).norm().atan2(n.dot(&reference).abs()).to_degrees();
            prop_assert!(angle < 1e-4, "{}", angle);
            prop_assert!((f64::from(fast.curvature) - curvature).abs() < 1e-5);
        }
    }

    #[test]
    fn collinear_points_give_no_normal() {
        let mut m = Moments::default();
        for k in 0..3 {
            m.add([f64::from(k) * 0.03, 0.0, 0.0]);
        }
        assert!(pca_normal(&m).is_none());
    }

    #[test]
    fn cells_with_fewer_than_three_valid_neighbours_get_no_normal() {
        let g = GridGeometry::from_lengths(0.15, 0.15, 0.03);
        let heights = vec![0.0f32; g.cells()];
        let mut valid = vec![false; g.cells()];
        // An L of three cells: the corner has 2 neighbours, so nobody has 3.
        for (r, c) in [(2, 2), (2, 3), (3, 2)] {
            valid[g.index(r, c)] = true;
        }
        let mut normals = vec![[0.0; 3]; g.cells()];
        let mut has = vec![false; g.cells()];
        let mut curvature = vec![0.0; g.cells()];
        let field = NormalField {
            normals: &mut normals,
            has_normal: &mut has,
            curvature: &mut curvature,
        };
        assert_eq!(estimate_normals(&g, &heights, &valid, 3, field), 0);
        valid[g.index(3, 3)] = true;
        let field = NormalField {
            normals: &mut normals,
            has_normal: &mut has,
            curvature: &mut curvature,
        };
        // Now each of the four cells of the 2x2 block has exactly 3 valid neighbours.
        assert_eq!(estimate_normals(&g, &heights, &valid, 3, field), 4);
        let n = normals[g.index(2, 2)];
        assert!(n[0].abs() < 1e-6 && n[1].abs() < 1e-6 && (n[2] - 1.0).abs() < 1e-6);
    }
}
