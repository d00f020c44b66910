//! The one integration-test binary; each area of shgrain is a module in `tests/`.
//!
//! Tests that need `../shared/data` (outside the repository) skip with a message when it is
//! absent: see [`common::shared_data`]. Tests whose external program is absent call
//! [`common::skip`], which fails instead under `SHGRAIN_REQUIRE_EXTERNAL=1` (set by `.ci/run`).

mod blender;
mod clump;
mod cluster;
mod common;
mod core;
mod desc;
mod ffi;
mod frame;
mod gen;
mod io;
mod meshlab;
mod ship;
mod stats;
