//! DEM input files.
