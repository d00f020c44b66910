//! # shgrain
//!
//! Spherical-harmonics (SH) models of soil and rock grains, after the method of the thesis
//! *Statistical Analysis of Spherical Harmonics Representations of Soil Particles*.
//!
//! ## What it computes, by module
//! * [`mesh`]: the triangle-mesh type, exact mass properties ([`mesh::mass`]), geodesic
//!   spheres ([`mesh::sphere`]).
//! * [`frame`]: the principal frame of a grain (centroid, inertia axes, a < b < c along
//!   x, y, z) and the equivalent-ellipsoid semi-axes.
//! * [`sh`]: real orthonormal SH conventions and coefficient sets, Legendre recurrences,
//!   Gauss–Legendre grids, transforms, element quadratures, filters, analytic shapes.
//! * [`raycast`]: the radial function r(θ, φ) of a mesh by ray casting from the centroid.
//! * [`fit`]: mesh → principal frame → r(θ, φ) → coefficients.
//! * [`reconstruct`]: coefficients → closed triangle mesh.
//! * [`clump`]: sphere clumps of grains (greedy inscribed spheres on an exact distance
//!   transform) and the exact-to-quadrature mass properties of unions of balls.
//! * [`dem`]: DEM input files (LIGGGHTS, YADE, LAMMPS, PFC, MercuryDPM) over `impl Write`.
//! * [`io`]: the only code that reads or writes files.
//!
//! ## Rules
//! Everything outside [`io`] takes and returns in-memory values (no I/O). Units are those of
//! the input (a mesh in metres gives coefficients in metres).
#![warn(missing_docs)]

pub mod error;
pub mod mesh;
pub mod sh;
pub mod clump;
pub mod dem;

pub use error::{Error, Result};
pub use mesh::Mesh;
pub mod fit;
pub mod frame;
pub mod io;
pub mod raycast;
pub mod reconstruct;
pub mod cli;
