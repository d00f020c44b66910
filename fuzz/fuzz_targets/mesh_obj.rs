//! Fuzz target: Obj bytes through the mesh reader ([`shgrain::io::mesh::decode_mesh`]), as
//! `shgrain fit` reads a file; with and without polygon triangulation.
#![no_main]
use libfuzzer_sys::fuzz_target;
use shgrain::io::mesh::{decode_mesh, MeshFormat, ReadOptions};

fuzz_target!(|data: &[u8]| {
    let triangulate = data.first().is_some_and(|b| b & 1 == 1);
    let _ = decode_mesh(data, MeshFormat::Obj, None, &ReadOptions { triangulate_polygons: triangulate });
});
