//! Fuzz target: glTF JSON and GLB bytes through the mesh reader. No base folder is given, so
//! any buffer URI other than a `data:` URI must be refused without touching the file system.
#![no_main]
use libfuzzer_sys::fuzz_target;
use shgrain::io::mesh::{decode_mesh, MeshFormat, ReadOptions};

fuzz_target!(|data: &[u8]| {
    let format = if data.starts_with(b"glTF") { MeshFormat::Glb } else { MeshFormat::Gltf };
    let _ = decode_mesh(data, format, None, &ReadOptions::default());
});
