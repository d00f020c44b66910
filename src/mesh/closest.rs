//! The closest point of a triangle to a point: the one routine behind every exact
//! point–mesh distance in shgrain (the inscribed sphere's signed distance and the clumps'
//! inscribed radii).

use super::mass::{dot, sub};

/// The part of a triangle that holds the closest point: its interior, a corner (0, 1, 2 for
/// `a`, `b`, `c`) or an edge (the two corners).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Feature {
    /// The interior of the face.
    Face,
    /// A corner.
    Vertex(usize),
    /// An edge, by its two corners.
    Edge(usize, usize),
}

/// The exact closest point to `p` on triangle `abc` and the feature it lies on, by the
/// Voronoi regions of the corners, edges and face (Ericson 2005, *Real-Time Collision
/// Detection* §5.1.5). A degenerate triangle gives a point of it (a corner or an edge point).
pub fn closest_point_on_triangle(p: [f64; 3], [a, b, c]: [[f64; 3]; 3]) -> ([f64; 3], Feature) {
    let ab = sub(b, a);
    let ac = sub(c, a);
    let ap = sub(p, a);
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, Feature::Vertex(0));
    }
    let bp = sub(p, b);
    let (d3, d4) = (dot(ab, bp), dot(ac, bp));
    if d3 >= 0.0 && d4 <= d3 {
        return (b, Feature::Vertex(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (axpy(a, ab, v), Feature::Edge(0, 1));
    }
    let cp = sub(p, c);
    let (d5, d6) = (dot(ab, cp), dot(ac, cp));
    if d6 >= 0.0 && d5 <= d6 {
        return (c, Feature::Vertex(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (axpy(a, ac, w), Feature::Edge(0, 2));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (axpy(b, sub(c, b), w), Feature::Edge(1, 2));
    }
    let den = 1.0 / (va + vb + vc);
    let (v, w) = (vb * den, vc * den);
    ([a[0] + ab[0] * v + ac[0] * w, a[1] + ab[1] * v + ac[1] * w, a[2] + ab[2] * v + ac[2] * w], Feature::Face)
}

fn axpy(a: [f64; 3], d: [f64; 3], t: f64) -> [f64; 3] {
    [a[0] + t * d[0], a[1] + t * d[1], a[2] + t * d[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closest_point_regions() {
        let t = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let (q, f) = closest_point_on_triangle([0.2, 0.2, 3.0], t);
        assert!((q[0] - 0.2).abs() < 1e-15 && (q[1] - 0.2).abs() < 1e-15 && q[2] == 0.0 && f == Feature::Face, "{q:?}");
        assert_eq!(closest_point_on_triangle([-1.0, -1.0, 0.0], t), (t[0], Feature::Vertex(0)));
        assert_eq!(closest_point_on_triangle([2.0, -0.5, 0.0], t), (t[1], Feature::Vertex(1)));
        assert_eq!(closest_point_on_triangle([-0.5, 2.0, 1.0], t), (t[2], Feature::Vertex(2)));
        assert_eq!(closest_point_on_triangle([0.5, -2.0, 1.0], t), ([0.5, 0.0, 0.0], Feature::Edge(0, 1)));
        assert_eq!(closest_point_on_triangle([-3.0, 0.25, -1.0], t), ([0.0, 0.25, 0.0], Feature::Edge(0, 2)));
        let (q, f) = closest_point_on_triangle([1.0, 1.0, 0.0], t);
        assert!((q[0] - 0.5).abs() < 1e-15 && (q[1] - 0.5).abs() < 1e-15 && f == Feature::Edge(1, 2), "{q:?}");
    }
}
