//! # shgrain
//!
//! Spherical-harmonics (SH) models of soil and rock grains, after the method of the thesis
//! *Statistical Analysis of Spherical Harmonics Representations of Soil Particles*.
//!
//! ## What it computes, by module
//! * [`mesh`]: the triangle-mesh type, exact mass properties ([`mesh::mass`]), geodesic
//!   spheres ([`mesh::sphere`]), exact welding ([`mesh::weld`]), topology ([`mesh::topology`]),
//!   triage and the outer shell of scanned grains ([`mesh::triage`]).
//! * [`frame`]: the principal frame of a grain (centroid, inertia axes, a < b < c along
//!   x, y, z) and the equivalent-ellipsoid semi-axes.
//! * [`sh`]: real orthonormal SH conventions and coefficient sets, Legendre recurrences,
//!   Gauss–Legendre grids, transforms, element rules, filters, analytic shapes.
//! * [`raycast`]: the radial function r(θ, φ) of a mesh by ray casting from the centroid.
//! * [`fit`]: mesh → principal frame → r(θ, φ) → coefficients.
//! * [`reconstruct`]: coefficients → closed triangle mesh.
//! * [`stats`]: population statistics: size/shape normalisation, PCA, clustering,
//!   hypothesis tests, manufactured populations.
//! * [`generate`]: generative models of populations (Gaussian, Nataf, KDE, manifold KDE),
//!   sampling, and the comparison of virtual with real grains.
//! * [`descriptors`]: shape descriptors of meshes and SH forms (chapter 3): volume, area,
//!   inertia, equivalent ellipsoid, sphericity, convexity, curvatures, inscribed sphere, roundness.
//! * [`io`]: the only code that reads or writes files (mesh formats: [`io::mesh`]).
//! * [`ffi`]: the C ABI (`libshgrain.so`, `include/shgrain.h`), the only `extern "C"` code.
//! * [`clump`]: sphere clumps of grains (greedy inscribed spheres on an exact distance
//!   transform) and the exact-to-quadrature mass properties of unions of balls.
//! * [`dem`]: DEM input files (LIGGGHTS, YADE, LAMMPS, PFC, MercuryDPM) over `impl Write`.
//! * [`psd`]: particle-size distributions (sieve tables, log-normal laws; mass and number bases).
//!
//! ## Rules
//! Everything outside [`io`] takes and returns in-memory values (no I/O). Units are those of
//! the input (a mesh in metres gives coefficients in metres).
#![warn(missing_docs)]

pub mod clump;
pub mod dem;
pub mod descriptors;
pub mod error;
pub mod generate;
pub mod mesh;
pub mod psd;
pub mod sh;
pub mod stats;

pub use error::{Error, Result};
pub use mesh::Mesh;
pub mod cli;
pub mod ffi;
pub mod fit;
pub mod frame;
pub mod io;
pub mod limits;
pub mod raycast;
pub mod reconstruct;
#[cfg(test)]
pub(crate) mod testing;
