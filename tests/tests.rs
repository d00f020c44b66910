//! The one integration-test binary; each area of shgrain is a module in `tests/`.
//!
//! Tests that need `../shared/data` (outside the repository) skip with a message when it is
//! absent: see [`common::shared_data`].

mod common;
mod blender;
mod core;
mod ffi;
mod io;
mod meshlab;
mod gen;
mod stats;
mod desc;
mod clump;
