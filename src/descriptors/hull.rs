//! Convex hull and convexity `C = V_hull / V` (thesis eq. 3.21).
//!
//! The hull is Qhull's Quickhull (Barber, Dobkin & Huhdanpaa 1996, *The Quickhull algorithm
//! for convex hulls*, ACM TOMS 22(4)) through the `qhull` crate, which builds the reentrant C
//! library from source: the same code as scipy's `ConvexHull` and the hull MeshLab trusts,
//! and it handles round-off by merging facets (no hand-written predicates here). Option `Qt`
//! triangulates the output; the volume is the sum of the tetrahedra from an interior point
//! (the mean of the hull vertices) to each facet, which is exact for the polytope.

use crate::error::{Error, Result};
use qhull::Qh;

/// A convex hull: its triangles (indices into the input points) and volume.
#[derive(Debug, Clone)]
pub struct Hull {
    /// Triangles of the hull (indices into the input points), orientation not normalised.
    pub triangles: Vec<[u32; 3]>,
    /// Hull volume (length³).
    pub volume: f64,
    /// Hull surface area (length²).
    pub area: f64,
}

/// The convex hull of `points`.
///
/// # Errors
/// [`Error::Numeric`] for fewer than 4 points, non-finite coordinates, or points that span
/// no volume (all coplanar): Qhull's error code is in the message.
///
/// # Performance
/// O(n log n) expected (Quickhull).
pub fn convex_hull(points: &[[f64; 3]]) -> Result<Hull> {
    if points.len() < 4 {
        return Err(Error::Numeric(format!("convex hull of {} points: at least 4 are needed", points.len())));
    }
    if let Some(i) = points.iter().position(|p| p.iter().any(|v| !v.is_finite())) {
        return Err(Error::Numeric(format!("convex hull: point {i} is not finite: {:?}", points[i])));
    }
    let qh = Qh::builder()
        .compute(true)
        .capture_stderr(false)
        .qhull_args(["Qt"])
        .map_err(|e| Error::Numeric(format!("qhull arguments: {e:?}")))?
        .build_from_iter(points.iter().map(|p| p.iter().copied()))
        .map_err(|e| Error::Numeric(format!("convex hull failed (points coplanar or degenerate?): qhull error {}", e.kind.error_code())))?;
    let mut triangles = Vec::new();
    for f in qh.facets() {
        let vs = f.vertices().ok_or_else(|| Error::Numeric("qhull facet without vertices".into()))?;
        let idx: Vec<u32> = vs.iter().filter_map(|v| v.index(&qh)).map(|i| i as u32).collect();
        if idx.len() != 3 {
            return Err(Error::Numeric(format!("qhull returned a facet of {} vertices with option Qt", idx.len())));
        }
        triangles.push([idx[0], idx[1], idx[2]]);
    }
    let mut used: Vec<u32> = triangles.iter().flatten().copied().collect();
    used.sort_unstable();
    used.dedup();
    let mut o = [0.0; 3];
    for &i in &used {
        for a in 0..3 {
            o[a] += points[i as usize][a];
        }
    }
    let o = o.map(|x| x / used.len() as f64);
    let (mut volume, mut area) = (0.0, 0.0);
    for t in &triangles {
        let [a, b, c] = t.map(|i| points[i as usize]);
        let (u, v, w) = (sub(a, o), sub(b, o), sub(c, o));
        volume += dot(u, cross(v, w)).abs() / 6.0;
        let n = cross(sub(b, a), sub(c, a));
        area += 0.5 * dot(n, n).sqrt();
    }
    Ok(Hull { triangles, volume, area })
}

use crate::mesh::mass::{cross, dot, sub};

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn cube_with_interior_and_coplanar_points() {
        let mut p: Vec<[f64; 3]> =
            (0..8).map(|i| [(i & 1) as f64 * 2.0, ((i >> 1) & 1) as f64 * 3.0, ((i >> 2) & 1) as f64 * 5.0]).collect();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        for _ in 0..500 {
            p.push([rng.gen_range(0.0..2.0), rng.gen_range(0.0..3.0), rng.gen_range(0.0..5.0)]);
        }
        // points exactly on faces and edges
        for _ in 0..100 {
            p.push([0.0, rng.gen_range(0.0..3.0), rng.gen_range(0.0..5.0)]);
            p.push([rng.gen_range(0.0..2.0), 3.0, 5.0]);
        }
        let h = convex_hull(&p).unwrap();
        assert!((h.volume - 30.0).abs() < 1e-12, "{}", h.volume);
        assert!((h.area - 62.0).abs() < 1e-12, "{}", h.area);
    }

    #[test]
    fn flat_input_is_an_error() {
        let p: Vec<[f64; 3]> = (0..20).map(|i| [i as f64, (i * i) as f64, 0.0]).collect();
        assert!(convex_hull(&p).is_err());
        assert!(convex_hull(&p[..3]).is_err());
    }
}
