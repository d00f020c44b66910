//! Sphere clumps of grains: overlapping spheres that stand in for a grain in DEM codes.
//!
//! A clump is built from a closed, outward-oriented triangle mesh of the grain:
//! 1. the mesh is moved into its principal frame (centroid at the origin, axes of the
//!    principal moments `I1 ≥ I2 ≥ I3` along x, y, z; `local = R·(p − centroid)`);
//! 2. its interior is voxelised by exact ray parity ([`solid::voxelize`]) and the exact
//!    Euclidean distance transform ([`edt::squared_edt`]) gives every inside voxel its
//!    depth (distance to the surface, to within half a voxel);
//! 3. spheres are added greedily ([`generate`]): a centre is picked in the part of the
//!    interior not yet covered, and its radius is the *exact* distance from that centre to
//!    the mesh ([`crate::mesh::distance::SurfaceDistance`]), so every sphere is inscribed in the grain;
//! 4. the clump's exact-to-quadrature mass properties ([`union::union_properties`]) give
//!    its centre of mass, and the spheres are shifted so that it is at the origin.
//!
//! Methods ([`Method`]):
//! * [`Method::Edt`] (CLUMP's Euclidean idea): the next centre is the deepest point of the
//!   not-yet-covered region (the maximum of the EDT of the uncovered voxels), with the
//!   largest sphere inscribed in the grain there.
//! * [`Method::Coverage`]: among candidate centres (the deepest uncovered points and the
//!   centres of the largest inscribed spheres in the uncovered region) the one whose
//!   inscribed sphere covers the most uncovered voxels (greedy set cover).
//!
//! Either keeps adding spheres until the [`Target`] is met: a sphere count, a relative volume
//! error (checked with the accurate union volume) or a mean surface deviation.
//!
//! Units are those of the mesh; densities are 1 (multiply volume and inertia by ρ).

pub mod cover;
pub mod edt;
pub mod exposed;
pub mod generate;
pub mod quality;
pub mod solid;
pub mod union;

pub use generate::{clump_mesh, Clump, ClumpOptions, Method, Target};
pub use quality::Quality;

/// A sphere: centre `c` and radius `r` (length units of the grain).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Centre.
    pub c: [f64; 3],
    /// Radius (> 0).
    pub r: f64,
}
