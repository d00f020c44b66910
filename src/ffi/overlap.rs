//! Overlap of placed grains through the ABI (the non-overlap check of the Blender add-on's
//! assemblies): [`crate::mesh::overlap::overlapping_pairs`].

use super::{arg, guard, out, shg_status, slice};
use crate::ffi::mesh::shg_mesh;
use crate::mesh::overlap::overlapping_pairs;

/// Counts the pairs of `meshes[0..n_meshes]` whose solids overlap (share a point; touching
/// counts), each mesh being closed and outward, in the same coordinates (placed grains).
/// Writes the count to `*out_count` and the first overlapping pair `(i, j)`, `i < j`, in
/// increasing order, to `out_first[0..2]` (`SIZE_MAX, SIZE_MAX` when there is none).
///
/// # Errors
/// `SHG_ERR_NULL_ARGUMENT` (NULL `meshes` with `n_meshes > 0`, a NULL entry, NULL outputs).
///
/// # Performance
/// A bounding-box sweep finds the candidate pairs (O(n log n) for separated grains); each
/// candidate costs O(Fa'·Fb') triangle tests in the boxes' intersection plus O(F) for
/// containment. Candidates run in parallel.
#[no_mangle]
pub extern "C" fn shg_mesh_count_overlaps(
    meshes: *const *const shg_mesh,
    n_meshes: usize,
    out_count: *mut usize,
    out_first: *mut usize,
) -> shg_status {
    guard(|| {
        let list = slice(meshes, n_meshes, "meshes")?;
        let ms = list.iter().map(|&p| arg(p, "meshes[i]").map(|m| &m.mesh)).collect::<Result<Vec<_>, _>>()?;
        let count = out(out_count, "out_count")?;
        if out_first.is_null() {
            return Err(super::FfiError::Null("out_first"));
        }
        let pairs = overlapping_pairs(&ms);
        let first = pairs.first().copied().unwrap_or((usize::MAX, usize::MAX));
        *count = pairs.len();
        // SAFETY: the caller promises `out_first` points to 2 writable `size_t`.
        unsafe {
            *out_first = first.0;
            *out_first.add(1) = first.1;
        }
        Ok(())
    })
}
