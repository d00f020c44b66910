//! The not-yet-covered inside voxels of a greedy pass, with prefix counts per voxel column
//! (along z) so that the uncovered voxels of a ball are counted in O(columns), not O(voxels).

use super::solid::VoxelGrid;

/// Uncovered inside voxels (flat index `(i·ny + j)·nz + k`, as [`VoxelGrid`]).
pub struct Coverage {
    dims: [usize; 3],
    /// `true` for an inside voxel that no sphere covers yet.
    pub uncovered: Vec<bool>,
    /// Per column `(i, j)`: `prefix[col·(nz+1) + k]` = uncovered voxels with index `< k`.
    prefix: Vec<u32>,
    /// Columns changed since the last [`Coverage::refresh`].
    dirty: Vec<usize>,
    /// Number of inside voxels covered so far.
    pub n_covered: usize,
}

impl Coverage {
    /// Nothing covered: every inside voxel of `grid` is uncovered.
    pub fn new(grid: &VoxelGrid) -> Self {
        let [nx, ny, nz] = grid.dims;
        let mut c = Coverage {
            dims: grid.dims,
            uncovered: grid.inside.clone(),
            prefix: vec![0; nx * ny * (nz + 1)],
            dirty: (0..nx * ny).collect(),
            n_covered: 0,
        };
        c.refresh();
        c
    }

    /// Marks voxel `id` covered; `true` when it was an uncovered inside voxel.
    pub fn cover(&mut self, id: usize) -> bool {
        if !self.uncovered[id] {
            return false;
        }
        self.uncovered[id] = false;
        self.n_covered += 1;
        let col = id / self.dims[2];
        if self.dirty.last() != Some(&col) {
            self.dirty.push(col);
        }
        true
    }

    /// Brings the column counts up to date after [`Coverage::cover`] calls.
    pub fn refresh(&mut self) {
        let nz = self.dims[2];
        for &col in &self.dirty {
            let p = &mut self.prefix[col * (nz + 1)..(col + 1) * (nz + 1)];
            let u = &self.uncovered[col * nz..(col + 1) * nz];
            for k in 0..nz {
                p[k + 1] = p[k] + u[k] as u32;
            }
        }
        self.dirty.clear();
    }

    /// Number of uncovered voxels whose centre lies in the ball of radius `r` (length units
    /// of `grid`) about the centre of voxel `ci` (counts as of the last refresh).
    pub fn count_ball(&self, grid: &VoxelGrid, ci: usize, r: f64) -> usize {
        self.count_columns(ci, &BallColumns::new(r / grid.h, self.dims))
    }

    /// [`Coverage::count_ball`] with the ball's columns given (the same count).
    ///
    /// # Performance
    /// O(columns): two prefix reads per column. A ball whose bounding box lies inside the grid
    /// (the usual case: deep centres) reads them at fixed offsets from the centre, with no
    /// clipping; one touching the border clips column by column.
    pub fn count_columns(&self, ci: usize, ball: &BallColumns) -> usize {
        let [nx, ny, nz] = self.dims;
        let k0 = ci % nz;
        let j0 = (ci / nz) % ny;
        let i0 = ci / (ny * nz);
        let m = ball.m as usize;
        if ball.dims == self.dims && i0 >= m && i0 + m < nx && j0 >= m && j0 + m < ny && k0 >= m && k0 + m < nz {
            // every column is whole: prefix indices (i·ny + j)·(nz + 1) + k at fixed offsets
            let base = (i0 * ny + j0) * (nz + 1) + k0;
            let p = &self.prefix[base - ball.reach..=base + ball.reach + 1];
            let (mut hi, mut lo) = (0u32, 0u32);
            for &(l, h) in &ball.offsets {
                hi = hi.wrapping_add(p[h as usize]);
                lo = lo.wrapping_add(p[l as usize]);
            }
            return hi.wrapping_sub(lo) as usize;
        }
        let mut n = 0;
        for &(di, dj, mk) in &ball.cols {
            let (i, j) = (i0 as i64 + di, j0 as i64 + dj);
            if i < 0 || i >= nx as i64 || j < 0 || j >= ny as i64 {
                continue;
            }
            let kl = (k0 as i64 - mk).max(0) as usize;
            let kh = ((k0 as i64 + mk) as usize).min(nz - 1);
            let p = &self.prefix[(i as usize * ny + j as usize) * (nz + 1)..];
            n += (p[kh + 1] - p[kl]) as usize;
        }
        n
    }
}

/// The voxel columns of a ball about a voxel centre: `(di, dj, mk)` = the column at offset
/// `(di, dj)` holds the voxels `k0 − mk ..= k0 + mk` (radius in voxel units), and the same
/// columns as prefix-sum offsets for a grid of given dimensions.
pub struct BallColumns {
    cols: Vec<(i64, i64, i64)>,
    /// `⌊rv⌋`: every column lies within `m` voxels of the centre along each axis.
    m: i64,
    /// The grid dimensions `offsets` are for.
    dims: [usize; 3],
    /// Per column, the prefix indices of its first voxel and one past its last, relative to
    /// `centre − reach` (centre = the prefix index `(i0·ny + j0)·(nz + 1) + k0`); all lie in
    /// `0 ..= 2·reach + 1`.
    offsets: Vec<(u32, u32)>,
    /// `(m·ny + m)·(nz + 1) + m`: how far the lowest offset lies below the centre.
    reach: usize,
}

impl BallColumns {
    /// The columns of the ball of radius `rv` voxels, for counts on a grid of `dims` voxels.
    pub fn new(rv: f64, dims: [usize; 3]) -> Self {
        // truncation is floor for these non-negative values (and no libm call)
        let m = rv as i64;
        let r2 = rv * rv;
        let mut cols = Vec::new();
        for di in -m..=m {
            let rem = r2 - (di * di) as f64;
            let mj = rem.max(0.0).sqrt() as i64;
            for dj in -mj..=mj {
                let rem2 = rem - (dj * dj) as f64;
                cols.push((di, dj, rem2.max(0.0).sqrt() as i64));
            }
        }
        let (ny, nz) = (dims[1] as i64, dims[2] as i64);
        let reach = ((m * ny + m) * (nz + 1) + m) as usize;
        let offsets = cols
            .iter()
            .map(|&(di, dj, mk)| {
                let c = (di * ny + dj) * (nz + 1) + reach as i64;
                ((c - mk) as u32, (c + mk + 1) as u32)
            })
            .collect();
        BallColumns { cols, m, dims, offsets, reach }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ball_counts_follow_coverage() {
        let dims = [9, 8, 7];
        let inside: Vec<bool> = (0..9 * 8 * 7).map(|i| (i * 31 + 7) % 5 != 0).collect();
        let grid = VoxelGrid { origin: [0.0; 3], h: 0.5, dims, inside: inside.clone() };
        let mut c = Coverage::new(&grid);
        let brute = |u: &[bool], ci: usize, r: f64| {
            let p = grid.center(ci);
            (0..u.len())
                .filter(|&i| u[i] && crate::mesh::mass::norm(crate::mesh::mass::sub(grid.center(i), p)) <= r * (1.0 + 1e-12))
                .count()
        };
        let ci = (4 * 8 + 3) * 7 + 3;
        assert_eq!(c.count_ball(&grid, ci, 1.3), brute(&inside, ci, 1.3));
        for id in (0..inside.len()).step_by(3) {
            c.cover(id);
        }
        c.refresh();
        for r in [0.4, 1.0, 1.3, 2.2, 3.0] {
            for ci in [ci, 0, inside.len() - 1] {
                assert_eq!(c.count_ball(&grid, ci, r), brute(&c.uncovered, ci, r), "r {r} voxel {ci}");
            }
        }
        assert_eq!(c.n_covered, (0..inside.len()).step_by(3).filter(|&i| inside[i]).count());
    }
}
