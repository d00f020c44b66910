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
    /// Number of voxels of the ball.
    total: usize,
    /// `round(rv²)`, and the flat voxel offsets `(di·ny + dj)·nz + dk` of the ball's voxels at
    /// exactly that squared distance from the centre (its rim; a few dozen).
    rim_sq: i64,
    rim: Vec<i64>,
    /// Per `di = −m ..= m`: the index in `cols` of its first column (`dj = −mj`); one more
    /// entry, `cols.len()`, closes the last row.
    row_start: Vec<usize>,
    /// The columns' half-lengths `mk`, in the order of `cols`.
    mk: Vec<i32>,
}

impl BallColumns {
    /// The columns of the ball of radius `rv` voxels, for counts on a grid of `dims` voxels.
    pub fn new(rv: f64, dims: [usize; 3]) -> Self {
        // truncation is floor for these non-negative values (and no libm call)
        let m = rv as i64;
        let r2 = rv * rv;
        let mut cols = Vec::new();
        let mut row_start = Vec::with_capacity(2 * m as usize + 2);
        for di in -m..=m {
            row_start.push(cols.len());
            let rem = r2 - (di * di) as f64;
            let mj = rem.max(0.0).sqrt() as i64;
            for dj in -mj..=mj {
                let rem2 = rem - (dj * dj) as f64;
                cols.push((di, dj, rem2.max(0.0).sqrt() as i64));
            }
        }
        row_start.push(cols.len());
        let (ny, nz) = (dims[1] as i64, dims[2] as i64);
        let reach = ((m * ny + m) * (nz + 1) + m) as usize;
        let offsets = cols
            .iter()
            .map(|&(di, dj, mk)| {
                let c = (di * ny + dj) * (nz + 1) + reach as i64;
                ((c - mk) as u32, (c + mk + 1) as u32)
            })
            .collect();
        let total = cols.iter().map(|&(_, _, mk)| (2 * mk + 1) as usize).sum();
        let rim_sq = (rv * rv).round() as i64;
        let mut rim = Vec::new();
        for &(di, dj, mk) in &cols {
            if di * di + dj * dj + mk * mk == rim_sq {
                let c = (di * ny + dj) * nz;
                rim.push(c + mk);
                if mk > 0 {
                    rim.push(c - mk);
                }
            }
        }
        let mk = cols.iter().map(|&(_, _, mk)| mk as i32).collect();
        BallColumns { cols, m, dims, offsets, reach, total, rim_sq, rim, row_start, mk }
    }

    /// Whether every voxel of `inner` about a centre `c` lies in this ball about `c + o`
    /// (voxel offsets), as sets of voxels: then `inner`'s count about `c` never exceeds this
    /// ball's count about `c + o`, whatever is covered and wherever the grid's border is
    /// (both counts read the same voxels, clipped to the same grid).
    ///
    /// # Performance
    /// O(columns of `inner`).
    pub fn contains_shifted(&self, inner: &BallColumns, o: [i64; 3]) -> bool {
        let dz = o[2].abs();
        for ri in 0..inner.row_start.len() - 1 {
            // inner row di holds dj = −mj ..= mj; it lies in this ball's row di − o[0]
            let ro = ri as i64 - inner.m - o[0] + self.m;
            if ro < 0 || ro as usize + 1 >= self.row_start.len() {
                return false;
            }
            let (ia, ib) = (inner.row_start[ri], inner.row_start[ri + 1]);
            let (oa, ob) = (self.row_start[ro as usize], self.row_start[ro as usize + 1]);
            let (mj_in, mj_out) = (((ib - ia) / 2) as i64, ((ob - oa) / 2) as i64);
            // inner dj ↦ dj − o[1]: the first one lands at index mj_out − mj_in − o[1] of the row
            let start = mj_out - mj_in - o[1];
            if start < 0 || start + (ib - ia) as i64 > (ob - oa) as i64 {
                return false;
            }
            let outer = &self.mk[oa + start as usize..oa + start as usize + (ib - ia)];
            if inner.mk[ia..ib].iter().zip(outer).any(|(&mi, &mo)| mi as i64 + dz > mo as i64) {
                return false;
            }
        }
        true
    }

    /// The number of inside voxels of this ball about voxel `ci`, when the ball is the depth
    /// ball of `ci` (radius `√sq` voxels, `sq` the squared EDT of `ci` to the nearest outside
    /// voxel centre, voxel units) and `inside` the grid's inside voxels: the same number as
    /// [`Coverage::count_columns`] before any voxel is covered, from the ball's rim alone.
    /// `None` when the ball is not that (another radius) or reaches the grid's border.
    ///
    /// Exact: every voxel nearer than `√sq` is inside (none outside is nearer), and the ball's
    /// columns hold every voxel at squared distance `< sq` and none beyond `sq` (the radius is
    /// `√sq` to rounding, far below the unit gap of integer squared distances), so only its
    /// rim, the voxels at exactly `sq`, can be outside.
    pub fn inside_count(&self, inside: &[bool], ci: usize, sq: f64) -> Option<usize> {
        let [nx, ny, nz] = self.dims;
        let (i0, j0, k0) = (ci / (ny * nz), (ci / nz) % ny, ci % nz);
        let m = self.m as usize;
        if sq != self.rim_sq as f64 || !(i0 >= m && i0 + m < nx && j0 >= m && j0 + m < ny && k0 >= m && k0 + m < nz) {
            return None;
        }
        let outside_rim = self.rim.iter().filter(|&&o| !inside[(ci as i64 + o) as usize]).count();
        Some(self.total - outside_rim)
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

    #[test]
    fn shifted_containment_is_that_of_the_voxel_sets() {
        let dims = [40, 40, 40];
        let set = |b: &BallColumns, o: [i64; 3]| -> std::collections::HashSet<[i64; 3]> {
            b.cols.iter().flat_map(|&(di, dj, mk)| (-mk..=mk).map(move |dk| [di + o[0], dj + o[1], dk + o[2]])).collect()
        };
        let radii = [0.4, 1.0, 1.5, 2.0, 2.3, 3.0, 3.2, 3.7, 4.0, 5.1];
        let (mut yes, mut no) = (0, 0);
        for &ri in &radii {
            let inner = BallColumns::new(ri, dims);
            for &ro in &radii {
                let outer = BallColumns::new(ro, dims);
                for o in [[0, 0, 0], [1, 0, 0], [0, -1, 0], [0, 0, 1], [1, 1, 0], [-1, 0, 1], [1, -1, -1], [2, 0, 0]] {
                    let (si, so) = (set(&inner, [0; 3]), set(&outer, o));
                    let want = si.is_subset(&so);
                    assert_eq!(outer.contains_shifted(&inner, o), want, "inner {ri}, outer {ro}, offset {o:?}");
                    if want {
                        yes += 1
                    } else {
                        no += 1
                    }
                }
            }
        }
        assert!(yes > 50 && no > 50, "{yes} contained, {no} not");
    }

    #[test]
    fn depth_ball_counts_from_the_rim_equal_the_column_counts() {
        // a lumpy solid (union of two balls and a slab) in a padded grid; every inside voxel's
        // depth ball, at the radius the greedy pass uses, counted both ways
        let dims = [30, 26, 22];
        let [nx, ny, nz] = dims;
        let inside: Vec<bool> = (0..nx * ny * nz)
            .map(|id| {
                let (i, j, k) = ((id / (ny * nz)) as f64, ((id / nz) % ny) as f64, (id % nz) as f64);
                let b1 = (i - 11.0).powi(2) + (j - 12.0).powi(2) + (k - 10.0).powi(2) <= 72.0;
                let b2 = (i - 19.3).powi(2) + (j - 13.1).powi(2) + (k - 11.4).powi(2) <= 40.0;
                let slab = (3.0..=26.0).contains(&i) && (4.0..=8.0).contains(&j) && (5.0..=16.0).contains(&k);
                b1 || b2 || slab
            })
            .collect();
        let h = 0.37;
        let grid = VoxelGrid { origin: [0.0; 3], h, dims, inside: inside.clone() };
        let outside: Vec<bool> = inside.iter().map(|&b| !b).collect();
        let sq = crate::clump::edt::squared_edt(&outside, dims);
        let cov = Coverage::new(&grid);
        let (mut fast, mut rims) = (0, 0);
        for ci in (0..inside.len()).filter(|&i| inside[i]) {
            let r = (sq[ci].sqrt() - 0.5) * h + 0.5 * h;
            let ball = BallColumns::new(r / h, dims);
            let slow = cov.count_columns(ci, &ball);
            if let Some(n) = ball.inside_count(&inside, ci, sq[ci]) {
                assert_eq!(n, slow, "voxel {ci}, sq {}", sq[ci]);
                fast += 1;
                rims += usize::from(n < ball.total);
            }
            assert_eq!(ball.inside_count(&inside, ci, sq[ci] + 1.0), None);
        }
        // the rim path answered for most voxels, and outside rim voxels were met
        assert!(fast > 2000 && rims > 500, "{fast} answered, {rims} with an outside rim voxel");
    }
}
