//! Mesh triage through the ABI: `shg_triage_rules` (a plain struct of the rules),
//! `shg_triage` (the report: fixed counts in `shg_triage_counts`, the shell's faces and the
//! reason as variable results) and the outer shell as a mesh of its own.

use super::mesh::{mesh_ref, shg_mesh};
use super::string::shg_string;
use super::{arg, fill, guard, guard_value, out, put, shg_status, FfiResult};
use crate::mesh::triage::{outer_shell, triage, PartKind, TriageReport, TriageRules, Verdict};
use crate::Error;

/// The rules of triage (see `shgrain::mesh::triage::TriageRules`); fill with
/// `shg_triage_rules_default` and change what you need. Flags are 0 (no) or 1 (yes).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct shg_triage_rules {
    /// Relative area below which a face is degenerate (default 1e-12).
    pub degenerate_rel_area: f64,
    /// A set-aside closed body above this fraction of the shell's volume makes the mesh
    /// defective (default 0.1).
    pub max_extra_body_fraction: f64,
    /// |winding number| above which a set-aside part is inside the shell (default 0.5).
    pub inside_winding: f64,
    /// Accept an outer shell with a hole (default 0).
    pub allow_open_shell: u32,
    /// Accept non-manifold edges on the outer shell (default 0).
    pub allow_non_manifold_shell: u32,
    /// Turn an inside-out shell outward (default 1).
    pub turn_outward: u32,
}

/// The fixed-size numbers of a triage report.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct shg_triage_counts {
    /// Vertices of the mesh.
    pub vertices: usize,
    /// Faces of the mesh.
    pub faces: usize,
    /// Boundary edges of the whole mesh.
    pub boundary_edges: usize,
    /// Non-manifold edges of the whole mesh.
    pub non_manifold_edges: usize,
    /// Degenerate faces (repeated index or zero area).
    pub degenerate_faces: usize,
    /// Edge-connected components of the non-degenerate faces.
    pub components: usize,
    /// Vertex-connected components of all faces.
    pub vertex_components: usize,
    /// Faces of the outer shell.
    pub shell_faces: usize,
    /// Boundary edges of the outer shell.
    pub shell_boundary_edges: usize,
    /// Non-manifold edges of the outer shell.
    pub shell_non_manifold_edges: usize,
    /// Degenerate faces kept in the shell because dropping them would open it.
    pub degenerate_kept: usize,
    /// Set-aside closed bodies inside the shell.
    pub cavities: usize,
    /// Set-aside bodies outside the shell.
    pub loose_fragments: usize,
    /// Set-aside open or zero-volume pieces inside the shell.
    pub suspended_pieces: usize,
    /// Set-aside groups of degenerate faces.
    pub degenerate_pieces: usize,
    /// Signed volume of the outer shell as given (negative: inside out).
    pub shell_volume: f64,
    /// 1 when every manifold edge is traversed in opposite directions.
    pub consistent: u32,
    /// 1 when the outer shell as given is outward.
    pub outward: u32,
    /// 1 when the mesh is usable (verdict), 0 when defective (see `shg_triage_reason`).
    pub usable: u32,
}

/// A triage report owned by the library.
pub struct shg_triage {
    pub(crate) report: TriageReport,
}

fn rules_of(r: *const shg_triage_rules) -> FfiResult<TriageRules> {
    // SAFETY: NULL or a valid struct (caller's promise).
    let Some(r) = (unsafe { r.as_ref() }) else { return Ok(TriageRules::default()) };
    let flag = |name: &str, v: u32| -> FfiResult<bool> {
        match v {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err(Error::Param(format!("triage rule {name} = {v} must be 0 or 1")).into()),
        }
    };
    for (name, v) in [
        ("degenerate_rel_area", r.degenerate_rel_area),
        ("max_extra_body_fraction", r.max_extra_body_fraction),
        ("inside_winding", r.inside_winding),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(Error::Param(format!("triage rule {name} = {v} must be finite and ≥ 0")).into());
        }
    }
    Ok(TriageRules {
        degenerate_rel_area: r.degenerate_rel_area,
        max_extra_body_fraction: r.max_extra_body_fraction,
        allow_open_shell: flag("allow_open_shell", r.allow_open_shell)?,
        allow_non_manifold_shell: flag("allow_non_manifold_shell", r.allow_non_manifold_shell)?,
        turn_outward: flag("turn_outward", r.turn_outward)?,
        inside_winding: r.inside_winding,
    })
}

/// Fills `rules` with the documented defaults.
#[no_mangle]
pub extern "C" fn shg_triage_rules_default(rules: *mut shg_triage_rules) -> shg_status {
    guard(|| {
        let o = out(rules, "rules")?;
        let d = TriageRules::default();
        *o = shg_triage_rules {
            degenerate_rel_area: d.degenerate_rel_area,
            max_extra_body_fraction: d.max_extra_body_fraction,
            inside_winding: d.inside_winding,
            allow_open_shell: d.allow_open_shell as u32,
            allow_non_manifold_shell: d.allow_non_manifold_shell as u32,
            turn_outward: d.turn_outward as u32,
        };
        Ok(())
    })
}

/// Triage of a mesh (`rules` NULL: the defaults): what the grain is, what else is there, and
/// the verdict. A defective mesh is a successful triage with `usable = 0`.
///
/// # Errors
/// `SHG_ERR_PARAM` for a rule out of range, `SHG_ERR_NULL_ARGUMENT`.
///
/// # Performance
/// O(#F log #F) plus a winding-number test per set-aside part (O(#F) each).
#[no_mangle]
pub extern "C" fn shg_mesh_triage(mesh: *const shg_mesh, rules: *const shg_triage_rules, out_triage: *mut *mut shg_triage) -> shg_status {
    guard(|| {
        let m = mesh_ref(mesh, "mesh")?;
        let r = rules_of(rules)?;
        let o = out(out_triage, "out_triage")?;
        put(o, shg_triage { report: triage(m, &r) });
        Ok(())
    })
}

/// The grain of a mesh: its outer closed shell, turned outward, as a new mesh (vertices
/// renumbered in order of first use). `rules` NULL: the defaults.
///
/// # Errors
/// `SHG_ERR_MESH` with the triage's reason when the mesh is defective, `SHG_ERR_PARAM`,
/// `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_mesh_outer_shell(mesh: *const shg_mesh, rules: *const shg_triage_rules, out_mesh: *mut *mut shg_mesh) -> shg_status {
    guard(|| {
        let m = mesh_ref(mesh, "mesh")?;
        let r = rules_of(rules)?;
        let o = out(out_mesh, "out_mesh")?;
        let (shell, _) = outer_shell(m, &r)?;
        put(o, shg_mesh { mesh: shell });
        Ok(())
    })
}

/// Releases a triage report; NULL does nothing.
#[no_mangle]
pub extern "C" fn shg_triage_free(t: *mut shg_triage) {
    guard_value((), || super::drop_handle(t))
}

/// The fixed-size numbers of the report.
#[no_mangle]
pub extern "C" fn shg_triage_counts_get(t: *const shg_triage, out_counts: *mut shg_triage_counts) -> shg_status {
    guard(|| {
        let r = &arg(t, "triage")?.report;
        let o = out(out_counts, "out_counts")?;
        *o = shg_triage_counts {
            vertices: r.vertices,
            faces: r.faces,
            boundary_edges: r.boundary_edges,
            non_manifold_edges: r.non_manifold_edges,
            degenerate_faces: r.degenerate_faces,
            components: r.components,
            vertex_components: r.vertex_components,
            shell_faces: r.shell.len(),
            shell_boundary_edges: r.shell_boundary_edges,
            shell_non_manifold_edges: r.shell_non_manifold_edges,
            degenerate_kept: r.degenerate_kept,
            cavities: r.count(PartKind::Cavity),
            loose_fragments: r.count(PartKind::LooseFragment),
            suspended_pieces: r.count(PartKind::SuspendedTriangles),
            degenerate_pieces: r.count(PartKind::DegenerateFaces),
            shell_volume: r.shell_volume,
            consistent: r.consistent as u32,
            outward: r.outward as u32,
            usable: (r.verdict == Verdict::Usable) as u32,
        };
        Ok(())
    })
}

/// Number of faces of the outer shell (0 for NULL).
#[no_mangle]
pub extern "C" fn shg_triage_shell_len(t: *const shg_triage) -> usize {
    guard_value(0, || arg(t, "triage").map_or(0, |t| t.report.shell.len()))
}

/// Copies the outer shell's face indices (into the input mesh, ascending) into `faces`,
/// which holds `len ≥ shg_triage_shell_len(t)` entries (else `SHG_ERR_BAD_SIZE`).
#[no_mangle]
pub extern "C" fn shg_triage_shell_copy_into(t: *const shg_triage, faces: *mut u32, len: usize) -> shg_status {
    guard(|| fill(&arg(t, "triage")?.report.shell, faces, len, "faces"))
}

/// Why the mesh is defective, or what was done when usable (e.g. "turned outward; set aside
/// 3 cavities").
#[no_mangle]
pub extern "C" fn shg_triage_reason(t: *const shg_triage, out_text: *mut *mut shg_string) -> shg_status {
    guard(|| {
        let r = &arg(t, "triage")?.report;
        let o = out(out_text, "out_text")?;
        put(o, shg_string::new(r.reason.clone()));
        Ok(())
    })
}
