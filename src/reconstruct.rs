//! SH coefficients → closed, consistently oriented triangle mesh.
//!
//! The vertices of a geodesic sphere ([`crate::mesh::sphere::geodesic_sphere`], `20·n²`
//! triangles) are pushed out to `r(θ, φ)·û`. The mesh is in the coefficients' frame (the
//! principal frame for fitted grains). Since the map from the unit sphere is radial and r > 0,
//! the result is closed, manifold and outward whenever the sphere is.

use crate::error::{Error, Result};
use crate::mesh::sphere::geodesic_sphere;
use crate::mesh::Mesh;
use crate::sh::transform::PointEval;
use crate::sh::Coeffs;

/// The surface `r(θ, φ)` of `coeffs` on a geodesic sphere of `20·resolution²` triangles
/// (`resolution` in 1..=1000).
///
/// # Errors
/// [`Error::Param`] for a resolution out of range; [`Error::Numeric`] where the series is not
/// a valid radial function (r ≤ 0 or not finite at some vertex: the SH form is not
/// star-shaped there), naming the first such direction.
///
/// # Performance
/// O(#V·lmax²) with #V = 10·resolution² + 2.
pub fn reconstruct(coeffs: &Coeffs, resolution: usize) -> Result<Mesh> {
    // the series' work is refused before the sphere is built
    check_resolution(resolution)?;
    crate::limits::check(&crate::limits::Request::GeodesicSphere { n: resolution, lmax: coeffs.lmax() })?;
    Reconstructor::new(resolution)?.reconstruct(coeffs)
}

/// [`Error::Param`] unless `resolution` is in 1..=1000.
fn check_resolution(resolution: usize) -> Result<()> {
    if (1..=1000).contains(&resolution) {
        Ok(())
    } else {
        Err(Error::Param(format!("resolution {resolution} is out of range (1..=1000)")))
    }
}

/// [`reconstruct`] for many grains at one resolution: the geodesic sphere and the angles of
/// its vertices are made once (the same meshes, bit for bit).
#[derive(Debug, Clone)]
pub struct Reconstructor {
    resolution: usize,
    sphere: Mesh,
    /// Per vertex of `sphere`.
    angles: Vec<Direction>,
}

/// Directions evaluated together by [`Reconstructor::reconstruct`].
const LANES: usize = 4;

/// A vertex direction's angles and the trigonometric values the series needs.
#[derive(Debug, Clone, Copy)]
struct Direction {
    theta: f64,
    phi: f64,
    /// `cos φ`, `|sin φ|`.
    cos_phi: f64,
    sin_phi: f64,
    /// `(sin θ, cos θ)`.
    trig: (f64, f64),
}

impl Reconstructor {
    /// The unit sphere of `20·resolution²` triangles and its vertices' angles.
    ///
    /// # Errors
    /// [`Error::Param`] for a resolution out of range (1..=1000).
    pub fn new(resolution: usize) -> Result<Self> {
        check_resolution(resolution)?;
        crate::limits::check(&crate::limits::Request::GeodesicSphere { n: resolution, lmax: 0 })?;
        let sphere = geodesic_sphere(resolution);
        let angles = sphere
            .positions
            .iter()
            .map(|p| {
                let (theta, phi) = (p[1].atan2(p[0]), p[2].clamp(-1.0, 1.0).acos());
                Direction { theta, phi, cos_phi: phi.cos(), sin_phi: phi.sin().abs(), trig: theta.sin_cos() }
            })
            .collect();
        Ok(Reconstructor { resolution, sphere, angles })
    }

    /// The surface `r(θ, φ)` of `coeffs` (see [`reconstruct`]).
    ///
    /// # Errors
    /// As [`reconstruct`].
    pub fn reconstruct(&self, coeffs: &Coeffs) -> Result<Mesh> {
        crate::limits::check(&crate::limits::Request::GeodesicSphere { n: self.resolution, lmax: coeffs.lmax() })?;
        let mut m = self.sphere.clone();
        let mut pe = PointEval::new(coeffs.lmax());
        let c = &coeffs.values;
        // four directions at a time (the same values as one at a time), the rest one by one
        let mut radii = Vec::with_capacity(self.angles.len());
        let mut quads = self.angles.chunks_exact(LANES);
        for d in &mut quads {
            let d: [Direction; LANES] = d.try_into().expect("chunks of LANES");
            radii.extend(pe.eval_trig_lanes(c, d.map(|d| d.cos_phi), d.map(|d| d.sin_phi), d.map(|d| d.trig)));
        }
        radii.extend(quads.remainder().iter().map(|d| pe.eval_trig(c, d.cos_phi, d.sin_phi, d.trig)));
        for ((p, &Direction { theta, phi, .. }), &r) in m.positions.iter_mut().zip(&self.angles).zip(&radii) {
            if !(r > 0.0 && r.is_finite()) {
                return Err(Error::Numeric(format!(
                    "r(theta={theta:.4}, phi={phi:.4}) = {r:e}: the SH form has no positive radius there (not a valid star-shaped surface)"
                )));
            }
            *p = p.map(|v| v * r);
        }
        Ok(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::mass::mass_properties;
    use crate::sh::analytic::Shape;
    use crate::sh::{Conventions, FrameKind};

    #[test]
    fn ellipsoid_reconstruction_converges_in_volume() {
        let s = Shape::Ellipsoid { a: 1.0, b: 1.3, c: 2.0 };
        let c = s.coefficients(20, 4.0).unwrap();
        let mut last = f64::INFINITY;
        for n in [8, 16, 32] {
            let m = reconstruct(&c, n).unwrap();
            assert_eq!(m.n_triangles(), 20 * n * n);
            let e = (mass_properties(&m).volume / s.volume() - 1.0).abs();
            assert!(e < last / 3.0, "{e} vs {last}");
            last = e;
        }
        assert!(last < 2e-3);
    }

    #[test]
    fn negative_radius_is_an_error() {
        let mut v = vec![0.0; 4];
        v[0] = 1.0;
        v[2] = 5.0; // strong Y_1^0 term: r < 0 near the south pole
        let c = Coeffs::new(v, Conventions::new(1, FrameKind::Input)).unwrap();
        let e = reconstruct(&c, 4).unwrap_err();
        assert!(e.to_string().contains("no positive radius"), "{e}");
        assert!(reconstruct(&c, 0).is_err());
    }
}
