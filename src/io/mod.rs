//! File input and output: the only part of the library that touches the file system.
//!
//! Every writer goes through [`atomic::write_atomic`], so a failed or interrupted run never
//! leaves a half-written output file.

pub mod anm;
pub mod atomic;
pub mod clump;
pub mod coeffs;
pub mod csv_text;
pub mod dem;
pub mod descriptors;
pub mod frames;
pub mod gltf;
pub mod mesh;
pub mod model;
pub mod obj;
pub mod ply;
pub mod psd;
pub mod stl;
