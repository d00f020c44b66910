//! Exact Euclidean distance transform of a voxel grid (Felzenszwalb & Huttenlocher 2012,
//! "Distance transforms of sampled functions": separable lower envelopes of parabolas).

/// Squared distance, in voxel units, from every voxel to the nearest voxel where
/// `feature` is `true` (`f64::INFINITY` everywhere when there is none). Flat index
/// `(i·ny + j)·nz + k`.
///
/// # Performance
/// O(voxels): three passes of the 1-D transform.
pub fn squared_edt(feature: &[bool], dims: [usize; 3]) -> Vec<f64> {
    let [nx, ny, nz] = dims;
    let mut d = vec![0.0; feature.len()];
    let nmax = nx.max(ny).max(nz);
    let mut f = vec![0.0; nmax];
    let mut out = vec![0.0; nmax];
    let mut v = vec![0usize; nmax];
    let mut z = vec![0.0; nmax + 1];
    // along z (contiguous): the input is 0 or ∞, so the 1-D transform is the squared distance
    // to the nearest feature of the line, found by two scans (the same integers)
    for (col, out) in feature.chunks_exact(nz).zip(d.chunks_exact_mut(nz)) {
        nearest_feature_sq(col, out);
    }
    // along y
    for i in 0..nx {
        for k in 0..nz {
            for j in 0..ny {
                f[j] = d[(i * ny + j) * nz + k];
            }
            dt1(&f[..ny], &mut out[..ny], &mut v, &mut z);
            for j in 0..ny {
                d[(i * ny + j) * nz + k] = out[j];
            }
        }
    }
    // along x
    for j in 0..ny {
        for k in 0..nz {
            for i in 0..nx {
                f[i] = d[(i * ny + j) * nz + k];
            }
            dt1(&f[..nx], &mut out[..nx], &mut v, &mut z);
            for i in 0..nx {
                d[(i * ny + j) * nz + k] = out[i];
            }
        }
    }
    d
}

/// The 1-D transform of a line of features (`true`) and non-features: `out[q]` = the squared
/// distance from `q` to the nearest feature (∞ when there is none). Equal to [`dt1`] of the
/// 0/∞ line: both are the minimum of the integers `(q − p)²` over the features `p`.
fn nearest_feature_sq(feature: &[bool], out: &mut [f64]) {
    let mut last = None;
    for (q, (&f, o)) in feature.iter().zip(out.iter_mut()).enumerate() {
        if f {
            last = Some(q);
        }
        *o = last.map_or(f64::INFINITY, |p| ((q - p) * (q - p)) as f64);
    }
    let mut next = None;
    for (q, (&f, o)) in feature.iter().zip(out.iter_mut()).enumerate().rev() {
        if f {
            next = Some(q);
        }
        if let Some(p) = next {
            *o = o.min(((p - q) * (p - q)) as f64);
        }
    }
}

/// 1-D squared distance transform of the sampled function `f` (∞ = no feature).
fn dt1(f: &[f64], out: &mut [f64], v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    // a line of features only (grid padding, the solid outside the grain) is its own transform
    if f.iter().all(|&x| x == 0.0) {
        out.iter_mut().for_each(|o| *o = 0.0);
        return;
    }
    let mut k: isize = -1;
    for q in 0..n {
        if !f[q].is_finite() {
            continue;
        }
        let qf = q as f64;
        loop {
            if k < 0 {
                k = 0;
                v[0] = q;
                z[0] = f64::NEG_INFINITY;
                z[1] = f64::INFINITY;
                break;
            }
            let p = v[k as usize];
            let pf = p as f64;
            let s = ((f[q] + qf * qf) - (f[p] + pf * pf)) / (2.0 * (qf - pf));
            if s <= z[k as usize] {
                k -= 1;
                continue;
            }
            k += 1;
            v[k as usize] = q;
            z[k as usize] = s;
            z[k as usize + 1] = f64::INFINITY;
            break;
        }
    }
    if k < 0 {
        out.iter_mut().for_each(|o| *o = f64::INFINITY);
        return;
    }
    let mut j = 0usize;
    for q in 0..n {
        let qf = q as f64;
        while z[j + 1] < qf {
            j += 1;
        }
        let p = v[j] as f64;
        out[q] = (qf - p) * (qf - p) + f[v[j]];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_brute_force() {
        let dims = [7, 5, 6];
        let n = dims[0] * dims[1] * dims[2];
        // a deterministic scatter of features
        let feat: Vec<bool> = (0..n).map(|i| (i * 7919 + 13) % 23 == 0).collect();
        let d = squared_edt(&feat, dims);
        for a in 0..n {
            let (ai, aj, ak) = (a / 30, (a / 6) % 5, a % 6);
            let mut best = f64::INFINITY;
            for b in 0..n {
                if feat[b] {
                    let (bi, bj, bk) = (b / 30, (b / 6) % 5, b % 6);
                    let s = (ai as f64 - bi as f64).powi(2) + (aj as f64 - bj as f64).powi(2) + (ak as f64 - bk as f64).powi(2);
                    best = best.min(s);
                }
            }
            assert_eq!(d[a], best, "voxel {a}");
        }
    }

    #[test]
    fn line_scans_equal_the_parabola_envelope() {
        for n in [1usize, 2, 7, 30] {
            for seed in 0..40usize {
                let feat: Vec<bool> = (0..n).map(|q| (q * 7 + seed * 13 + q * q * seed) % (2 + seed % 5) == 0).collect();
                let f: Vec<f64> = feat.iter().map(|&b| if b { 0.0 } else { f64::INFINITY }).collect();
                let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
                dt1(&f, &mut a, &mut vec![0; n], &mut vec![0.0; n + 1]);
                nearest_feature_sq(&feat, &mut b);
                assert_eq!(a, b, "n {n}, seed {seed}");
            }
        }
    }

    #[test]
    fn no_feature_is_infinite() {
        assert!(squared_edt(&[false; 8], [2, 2, 2]).iter().all(|v| v.is_infinite()));
    }
}
