//! Triage of scanned meshes: find the grain (the outer closed shell), say what else is there,
//! and decide whether the mesh is usable (thesis 2.1, Table 2.1).
//!
//! Real scans come inside-out, with loose fragments, internal cavities, suspended triangles
//! and degenerate faces. The procedure (see [`crate::mesh::topology`] for the definitions):
//! 1. **Degenerate faces** (repeated index or zero area) are taken out first and grouped into
//!    pieces by shared vertices. A typical scan defect is a pair of zero-area triangles
//!    `[a, b, a]` hanging on a shell edge `{a, b}`: each uses that edge twice, which is what
//!    makes it non-manifold in the raw mesh.
//! 2. The other faces are split into **edge-connected components**; each gets its boundary,
//!    non-manifold and orientation-flip counts and its signed volume.
//! 3. The **outer shell** is the component of largest |signed volume| (for closed components
//!    that is the body enclosing the most volume). If it is open, the degenerate faces are
//!    put back when that closes it (a zero-area sliver can be part of a closed surface);
//!    otherwise degenerate faces are dropped, which never opens the shell since they were
//!    not counted in its edges.
//! 4. Every other component is **set aside** and classified by the generalised winding
//!    number of its largest face's centroid with respect to the shell: inside and closed →
//!    [`PartKind::Cavity`]; inside and open or of zero volume → [`PartKind::SuspendedTriangles`];
//!    outside → [`PartKind::LooseFragment`]. Degenerate pieces not needed by the shell are set
//!    aside as [`PartKind::DegenerateFaces`].
//! 5. The **verdict** follows the [`TriageRules`]: the shell must be closed, manifold and
//!    consistently oriented; an inside-out shell is turned outward; no set-aside closed body
//!    may exceed a fraction of the shell's volume (several large bodies = glued or mixed
//!    grains, thesis Fig. 2.3).
//!
//! Nothing set aside is ever mixed into the shell: [`outer_shell`] returns the shell alone.

use super::topology::{
    component_info, degenerate_faces, dot, edge_components, vertex_components, winding_number, ComponentInfo, EdgeTable, UnionFind,
};
use super::Mesh;
use crate::error::{Error, Result};

/// The configurable rules of [`triage`]. [`Default`] gives the documented defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct TriageRules {
    /// Relative area below which a face is degenerate: `|(b−a)×(c−a)| ≤ rel·(longest side)²`.
    /// Default `1e-12` (zero up to rounding of `f32` input).
    pub degenerate_rel_area: f64,
    /// A set-aside closed body (cavity or loose fragment) whose |volume| exceeds this
    /// fraction of the shell's makes the mesh defective: "several large bodies" (glued or
    /// mixed grains). Default `0.1` (scan debris is far smaller: the shared stones' largest
    /// extra body is about 4% of their volume).
    pub max_extra_body_fraction: f64,
    /// Accept an outer shell with boundary edges (a hole). Default `false`: a hole makes the
    /// radial function undefined in some directions, so the mesh is defective.
    pub allow_open_shell: bool,
    /// Accept non-manifold edges on the outer shell (bodies glued along an edge). Default
    /// `false`.
    pub allow_non_manifold_shell: bool,
    /// Turn an inside-out shell (negative signed volume) outward. Default `true`; when
    /// `false` an inside-out shell makes the mesh defective.
    pub turn_outward: bool,
    /// |winding number| above which a set-aside part counts as inside the shell. Default 0.5.
    pub inside_winding: f64,
}

impl Default for TriageRules {
    fn default() -> Self {
        TriageRules {
            degenerate_rel_area: 1e-12,
            max_extra_body_fraction: 0.1,
            allow_open_shell: false,
            allow_non_manifold_shell: false,
            turn_outward: true,
            inside_winding: 0.5,
        }
    }
}

/// What a set-aside part is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PartKind {
    /// A closed body inside the outer shell (an internal void or inclusion).
    Cavity,
    /// A body (closed or not) outside the outer shell.
    LooseFragment,
    /// Open or zero-volume triangles inside the outer shell.
    SuspendedTriangles,
    /// A group of degenerate faces (repeated index or zero area), joined by shared vertices.
    DegenerateFaces,
}

impl PartKind {
    /// A short lower-case name (`cavity`, `loose fragment`, `suspended triangles`,
    /// `degenerate faces`).
    pub fn name(self) -> &'static str {
        match self {
            PartKind::Cavity => "cavity",
            PartKind::LooseFragment => "loose fragment",
            PartKind::SuspendedTriangles => "suspended triangles",
            PartKind::DegenerateFaces => "degenerate faces",
        }
    }
}

/// One part of the mesh that is not the grain.
#[derive(Debug, Clone, PartialEq)]
pub struct SetAside {
    /// What it is.
    pub kind: PartKind,
    /// Its faces (indices into the input mesh), ascending.
    pub faces: Vec<u32>,
    /// Whether it is closed (no boundary or non-manifold edge).
    pub closed: bool,
    /// Its signed volume as given in the file, length³ (0 for degenerate faces).
    pub volume: f64,
}

/// Usable or not.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The outer shell is a valid grain.
    Usable,
    /// The mesh breaks a rule; see [`TriageReport::reason`].
    Defective,
}

/// Everything [`triage`] found in one mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct TriageReport {
    /// Vertices of the mesh.
    pub vertices: usize,
    /// Faces of the mesh.
    pub faces: usize,
    /// Boundary edges of the whole mesh (all faces).
    pub boundary_edges: usize,
    /// Non-manifold edges of the whole mesh (all faces).
    pub non_manifold_edges: usize,
    /// Degenerate faces (repeated index or zero area).
    pub degenerate_faces: usize,
    /// Edge-connected components of the non-degenerate faces (bodies and pieces).
    pub components: usize,
    /// Vertex-connected components of all faces (parts touching at a vertex are one).
    pub vertex_components: usize,
    /// Every manifold edge of the mesh is traversed in opposite directions by its faces.
    pub consistent: bool,
    /// The outer shell, as given, is outward (positive signed volume).
    pub outward: bool,
    /// Faces of the outer shell (indices into the input mesh), ascending; empty if none.
    pub shell: Vec<u32>,
    /// Signed volume of the outer shell as given (negative: inside-out), length³.
    pub shell_volume: f64,
    /// Boundary edges of the outer shell.
    pub shell_boundary_edges: usize,
    /// Non-manifold edges of the outer shell.
    pub shell_non_manifold_edges: usize,
    /// Degenerate faces kept in the shell because dropping them would open it.
    pub degenerate_kept: usize,
    /// Everything that is not the shell.
    pub set_aside: Vec<SetAside>,
    /// The verdict.
    pub verdict: Verdict,
    /// Why defective, or what was done when usable (e.g. "turned outward; set aside 3 cavities").
    pub reason: String,
}

impl TriageReport {
    /// Number of set-aside parts of `kind`.
    pub fn count(&self, kind: PartKind) -> usize {
        self.set_aside.iter().filter(|p| p.kind == kind).count()
    }

    /// A one-line summary of the set-aside parts, e.g. `3 cavities (96 faces), 1 degenerate
    /// faces (2 faces)`; `nothing` when there are none.
    pub fn set_aside_summary(&self) -> String {
        let mut parts = Vec::new();
        for k in [PartKind::Cavity, PartKind::LooseFragment, PartKind::SuspendedTriangles, PartKind::DegenerateFaces] {
            let n = self.count(k);
            if n > 0 {
                let f: usize = self.set_aside.iter().filter(|p| p.kind == k).map(|p| p.faces.len()).sum();
                parts.push(format!("{n} × {} ({f} faces)", k.name()));
            }
        }
        if parts.is_empty() {
            "nothing".into()
        } else {
            parts.join(", ")
        }
    }
}

/// Triage of a mesh under `rules` (see the module docs for the procedure).
///
/// Never fails and never panics on a mesh whose indices are in range (an index out of range
/// or an empty mesh gives a defective verdict saying so).
///
/// # Performance
/// O(#V + #F) plus O(#shell faces) per set-aside part (winding numbers).
pub fn triage(mesh: &Mesh, rules: &TriageRules) -> TriageReport {
    let mut rep = TriageReport::empty(mesh);
    if let Err(e) = mesh.validate() {
        rep.reason = e.to_string();
        return rep;
    }
    let all = EdgeTable::new(mesh, |_| true);
    rep.boundary_edges = all.n_boundary();
    rep.non_manifold_edges = all.n_non_manifold();
    rep.consistent = all.n_inconsistent() == 0;
    rep.vertex_components = vertex_components(mesh, |_| true).1;

    let deg = degenerate_faces(mesh, rules.degenerate_rel_area);
    rep.degenerate_faces = deg.iter().filter(|&&d| d).count();
    let (labels, n) = edge_components(mesh, &all, |f| !deg[f]);
    rep.components = n;
    let info = component_info(mesh, &all, &labels, n);
    if n == 0 {
        rep.reason = format!("no outer shell: all {} faces are degenerate", rep.faces);
        rep.set_aside = degenerate_pieces(mesh, &deg);
        return rep;
    }
    let s = (0..n).max_by(|&a, &b| info[a].signed_volume.abs().total_cmp(&info[b].signed_volume.abs()).then(b.cmp(&a))).unwrap_or(0);
    let mut shell = Shell::of(&info[s]);
    if shell.boundary > 0 && rep.degenerate_faces > 0 {
        shell.close_with_degenerate(mesh, &deg);
    }
    rep.degenerate_kept = shell.degenerate_kept;
    rep.shell_volume = shell.volume;
    rep.outward = shell.volume > 0.0;
    rep.shell_boundary_edges = shell.boundary;
    rep.shell_non_manifold_edges = shell.non_manifold;

    rep.set_aside = classify_others(mesh, &info, s, &shell, rules);
    if shell.degenerate_kept == 0 {
        rep.set_aside.extend(degenerate_pieces(mesh, &deg));
    }

    let mut why = shell.problems(mesh, rules);
    why.extend(large_body_problems(&rep.set_aside, shell.volume, rules));
    if why.is_empty() {
        rep.verdict = Verdict::Usable;
        rep.reason = shell.what_was_done(&rep);
    } else {
        rep.reason = why.join("; ");
    }
    rep.shell = shell.faces;
    rep
}

impl TriageReport {
    /// The report before any check: the mesh's sizes, everything else empty, defective.
    fn empty(mesh: &Mesh) -> Self {
        TriageReport {
            vertices: mesh.positions.len(),
            faces: mesh.triangles.len(),
            boundary_edges: 0,
            non_manifold_edges: 0,
            degenerate_faces: 0,
            components: 0,
            vertex_components: 0,
            consistent: true,
            outward: false,
            shell: Vec::new(),
            shell_volume: 0.0,
            shell_boundary_edges: 0,
            shell_non_manifold_edges: 0,
            degenerate_kept: 0,
            set_aside: Vec::new(),
            verdict: Verdict::Defective,
            reason: String::new(),
        }
    }
}

/// The outer shell as triage builds it: its faces and edge counts, and its signed volume.
struct Shell {
    faces: Vec<u32>,
    volume: f64,
    boundary: usize,
    non_manifold: usize,
    inconsistent: usize,
    /// Degenerate faces put back to close it.
    degenerate_kept: usize,
}

impl Shell {
    fn of(c: &ComponentInfo) -> Self {
        Shell {
            faces: c.faces.clone(),
            volume: c.signed_volume,
            boundary: c.boundary_edges,
            non_manifold: c.non_manifold_edges,
            inconsistent: c.inconsistent_edges,
            degenerate_kept: 0,
        }
    }

    /// Puts the degenerate faces (`deg`) back into an open shell, only if that closes it.
    fn close_with_degenerate(&mut self, mesh: &Mesh, deg: &[bool]) {
        let mut in_shell = vec![false; mesh.triangles.len()];
        for &f in &self.faces {
            in_shell[f as usize] = true;
        }
        for (f, &d) in deg.iter().enumerate() {
            if d {
                in_shell[f] = true;
            }
        }
        let t = EdgeTable::new(mesh, |f| in_shell[f]);
        if t.n_boundary() == 0 && t.n_non_manifold() == 0 {
            let kept: Vec<u32> = (0..mesh.triangles.len() as u32).filter(|&f| deg[f as usize]).collect();
            self.faces.extend_from_slice(&kept);
            self.faces.sort_unstable();
            self.degenerate_kept = kept.len();
            self.boundary = 0;
            self.non_manifold = 0;
            self.inconsistent = t.n_inconsistent();
            // zero-area faces add nothing to the volume, up to rounding
            self.volume = component_info(mesh, &t, &labels_of(mesh.triangles.len(), &self.faces), 1)[0].signed_volume;
        }
    }

    /// What keeps the shell itself from being usable under `rules`.
    fn problems(&self, mesh: &Mesh, rules: &TriageRules) -> Vec<String> {
        let (sb, snm, sinc, shell_vol) = (self.boundary, self.non_manifold, self.inconsistent, self.volume);
        let mut why: Vec<String> = Vec::new();
        if sb > 0 && !rules.allow_open_shell {
            why.push(format!("outer shell is open: {sb} boundary edges (a hole)"));
        }
        if snm > 0 && !rules.allow_non_manifold_shell {
            why.push(format!("outer shell has {snm} non-manifold edges (bodies glued along edges)"));
        }
        if sinc > 0 {
            why.push(format!("outer shell orientation is inconsistent: {sinc} edges traversed the same way by both faces"));
        }
        if shell_vol < 0.0 && !rules.turn_outward {
            why.push("outer shell is inside-out (negative volume) and turning it outward is not allowed".into());
        }
        if shell_vol == 0.0 {
            why.push("outer shell encloses no volume".into());
        }
        if !shell_vol.is_finite() {
            let span = mesh.positions.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
            why.push(format!(
                "outer shell volume is {shell_vol} (not a finite number): coordinates up to {span:e} overflow double-precision \
                 arithmetic; rescale the mesh (e.g. to mm or m)"
            ));
        }
        why
    }

    /// The reason of a usable verdict: what was done to reach it, or that nothing was needed.
    fn what_was_done(&self, rep: &TriageReport) -> String {
        let mut done = Vec::new();
        if self.volume < 0.0 {
            done.push("inside-out shell turned outward".to_string());
        }
        if self.boundary > 0 {
            done.push(format!("open shell accepted ({} boundary edges)", self.boundary));
        }
        if self.degenerate_kept > 0 {
            done.push(format!("{} degenerate faces kept to close the shell", self.degenerate_kept));
        }
        if !rep.set_aside.is_empty() {
            done.push(format!("set aside {}", rep.set_aside_summary()));
        }
        if done.is_empty() {
            "clean closed outward shell".into()
        } else {
            done.join("; ")
        }
    }
}

/// Every component but the shell (`s`), classified by the winding number of its largest
/// face's centroid with respect to the shell.
fn classify_others(mesh: &Mesh, info: &[ComponentInfo], s: usize, shell: &Shell, rules: &TriageRules) -> Vec<SetAside> {
    let sign = if shell.volume < 0.0 { -1.0 } else { 1.0 };
    let mut out = Vec::new();
    for (c, ci) in info.iter().enumerate() {
        if c == s {
            continue;
        }
        let f = *ci.faces.iter().max_by(|&&a, &&b| tri_area2(mesh, a).total_cmp(&tri_area2(mesh, b))).expect("components have faces");
        let [a, b, d] = mesh.corners(f as usize);
        let p = [(a[0] + b[0] + d[0]) / 3.0, (a[1] + b[1] + d[1]) / 3.0, (a[2] + b[2] + d[2]) / 3.0];
        let w = sign * winding_number(mesh, &shell.faces, p);
        let inside = w.abs() > rules.inside_winding;
        let closed = ci.closed();
        let kind = if !inside {
            PartKind::LooseFragment
        } else if closed && ci.signed_volume != 0.0 {
            PartKind::Cavity
        } else {
            PartKind::SuspendedTriangles
        };
        out.push(SetAside { kind, faces: ci.faces.clone(), closed, volume: ci.signed_volume });
    }
    out
}

/// Closed set-aside bodies above `rules.max_extra_body_fraction` of the shell's volume:
/// large cavities first, then large bodies outside (glued or mixed grains).
fn large_body_problems(set_aside: &[SetAside], shell_vol: f64, rules: &TriageRules) -> Vec<String> {
    let mut why = Vec::new();
    for cavity in [true, false] {
        let big: Vec<&SetAside> = set_aside
            .iter()
            .filter(|p| {
                p.closed && (p.kind == PartKind::Cavity) == cavity && p.volume.abs() > rules.max_extra_body_fraction * shell_vol.abs()
            })
            .collect();
        if big.is_empty() {
            continue;
        }
        let largest = big.iter().map(|p| p.volume.abs()).fold(0.0, f64::max);
        let (n, s) = (big.len(), if big.len() == 1 { "y" } else { "ies" });
        let (f, l) = (rules.max_extra_body_fraction, largest / shell_vol.abs());
        why.push(if cavity {
            format!(
                "large internal cavity: {n} closed bod{s} inside the outer shell above {f:.3} of its volume (largest {l:.3}): \
                 a void or inclusion that the outer shell's volume, inertia and SH form do not subtract"
            )
        } else {
            format!("several large bodies: {n} set-aside bod{s} outside the outer shell above {f:.3} of its volume (largest {l:.3}), glued or mixed grains")
        });
    }
    why
}

fn labels_of(nf: usize, faces: &[u32]) -> Vec<u32> {
    let mut l = vec![u32::MAX; nf];
    for &f in faces {
        l[f as usize] = 0;
    }
    l
}

fn tri_area2(mesh: &Mesh, f: u32) -> f64 {
    let [a, b, c] = mesh.corners(f as usize);
    let n = super::topology::cross(super::topology::sub(b, a), super::topology::sub(c, a));
    dot(n, n)
}

/// Groups the degenerate faces by shared vertices, in order of their first face.
fn degenerate_pieces(mesh: &Mesh, deg: &[bool]) -> Vec<SetAside> {
    let mut uf = UnionFind::new(mesh.positions.len());
    for (f, t) in mesh.triangles.iter().enumerate() {
        if deg[f] {
            uf.union(t[0], t[1]);
            uf.union(t[1], t[2]);
        }
    }
    let (labels, n) = super::topology::label(mesh.triangles.len(), |f| uf.find(mesh.triangles[f][0]), |f| deg[f]);
    let mut out: Vec<SetAside> =
        (0..n).map(|_| SetAside { kind: PartKind::DegenerateFaces, faces: Vec::new(), closed: false, volume: 0.0 }).collect();
    for (f, &l) in labels.iter().enumerate() {
        if l != u32::MAX {
            out[l as usize].faces.push(f as u32);
        }
    }
    out
}

/// The grain of a mesh: its outer closed shell (see the module docs), turned outward, as a
/// mesh of its own (vertices renumbered in order of first use), with the triage report.
///
/// # Errors
/// [`Error::Mesh`] with the report's reason when the verdict is defective (an open or
/// non-manifold shell, several large bodies, …) or the mesh is invalid.
pub fn outer_shell(mesh: &Mesh, rules: &TriageRules) -> Result<(Mesh, TriageReport)> {
    let rep = triage(mesh, rules);
    if rep.verdict == Verdict::Defective {
        return Err(Error::Mesh(format!("defective mesh: {}", rep.reason)));
    }
    let mut remap = vec![u32::MAX; mesh.positions.len()];
    let mut out = Mesh { positions: Vec::new(), triangles: Vec::with_capacity(rep.shell.len()) };
    for &f in &rep.shell {
        let t = mesh.triangles[f as usize];
        let mut o = [0u32; 3];
        for k in 0..3 {
            let v = t[k] as usize;
            if remap[v] == u32::MAX {
                remap[v] = out.positions.len() as u32;
                out.positions.push(mesh.positions[v]);
            }
            o[k] = remap[v];
        }
        out.triangles.push(o);
    }
    if rep.shell_volume < 0.0 {
        out.flip();
    }
    Ok((out, rep))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::sphere::geodesic_sphere;

    fn add(m: &mut Mesh, b: &Mesh, scale: f64, off: [f64; 3], flip: bool) {
        let o = m.positions.len() as u32;
        m.positions.extend(b.positions.iter().map(|p| [scale * p[0] + off[0], scale * p[1] + off[1], scale * p[2] + off[2]]));
        m.triangles.extend(b.triangles.iter().map(|t| if flip { [t[0] + o, t[2] + o, t[1] + o] } else { [t[0] + o, t[1] + o, t[2] + o] }));
    }

    #[test]
    fn inside_out_sphere_with_cavity_fragment_and_suspended_pieces() {
        let s = geodesic_sphere(8);
        let mut m = Mesh::default();
        add(&mut m, &s, 1.0, [0.0; 3], true); // inside-out shell
        add(&mut m, &geodesic_sphere(2), 0.2, [0.3, 0.0, 0.0], false); // cavity (orientation as scans give it)
        add(&mut m, &geodesic_sphere(2), 0.1, [3.0, 0.0, 0.0], true); // loose fragment
        let o = m.positions.len() as u32;
        m.positions.extend([[0.0, 0.5, 0.0], [0.1, 0.5, 0.0], [0.0, 0.6, 0.0], [0.1, 0.6, 0.1]]);
        m.triangles.extend([[o, o + 1, o + 2], [o + 1, o + 3, o + 2]]); // open 2-triangle piece inside
        m.triangles.push([0, 1, 0]); // degenerate, hanging on the shell
        let r = triage(&m, &TriageRules::default());
        assert_eq!(r.verdict, Verdict::Usable, "{}", r.reason);
        assert!(!r.outward);
        assert_eq!(r.components, 4);
        assert_eq!(r.degenerate_faces, 1);
        assert_eq!(r.non_manifold_edges, 1);
        assert_eq!(r.boundary_edges, 4);
        assert_eq!((r.count(PartKind::Cavity), r.count(PartKind::LooseFragment)), (1, 1));
        assert_eq!((r.count(PartKind::SuspendedTriangles), r.count(PartKind::DegenerateFaces)), (1, 1));
        assert_eq!(r.shell.len(), s.triangles.len());
        let (shell, _) = outer_shell(&m, &TriageRules::default()).unwrap();
        let v = crate::mesh::mass::mass_properties(&shell).volume;
        let v0 = crate::mesh::mass::mass_properties(&s).volume;
        assert!((v - v0).abs() < 1e-13 * v0, "{v} vs {v0}");
        assert_eq!(shell.positions.len(), s.positions.len());
    }

    #[test]
    fn hole_and_glued_bodies_are_defective() {
        let mut m = geodesic_sphere(4);
        m.triangles.remove(7);
        let r = triage(&m, &TriageRules::default());
        assert_eq!(r.verdict, Verdict::Defective);
        assert!(r.reason.contains("outer shell is open: 3 boundary edges"), "{}", r.reason);
        let e = outer_shell(&m, &TriageRules::default()).unwrap_err().to_string();
        assert!(e.contains("defective mesh") && e.contains("hole"), "{e}");
        let r = triage(&m, &TriageRules { allow_open_shell: true, ..Default::default() });
        assert_eq!(r.verdict, Verdict::Usable, "{}", r.reason);

        let mut two = geodesic_sphere(4);
        add(&mut two, &geodesic_sphere(4), 0.9, [3.0, 0.0, 0.0], false);
        let r = triage(&two, &TriageRules::default());
        assert_eq!(r.verdict, Verdict::Defective);
        assert!(r.reason.contains("several large bodies"), "{}", r.reason);
        let r = triage(&two, &TriageRules { max_extra_body_fraction: 0.9, ..Default::default() });
        assert_eq!(r.verdict, Verdict::Usable, "{}", r.reason);
    }

    #[test]
    fn zero_area_sliver_needed_to_close_is_kept() {
        // a tetrahedron whose face [0,1,3] is split at the midpoint 4 of edge {0,1}; the
        // zero-area sliver [0,1,4] (three distinct, collinear vertices) closes the T-junction
        let m = Mesh {
            positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.5, 0.0, 0.0]],
            triangles: vec![[0, 2, 1], [0, 3, 2], [1, 2, 3], [0, 4, 3], [4, 1, 3], [0, 1, 4]],
        };
        let r = triage(&m, &TriageRules::default());
        assert_eq!(r.degenerate_faces, 1);
        assert_eq!(r.degenerate_kept, 1);
        assert_eq!(r.verdict, Verdict::Usable, "{}", r.reason);
        assert!(r.set_aside.is_empty());
        let (shell, _) = outer_shell(&m, &TriageRules::default()).unwrap();
        assert_eq!(shell.triangles.len(), 6);
        assert!((crate::mesh::mass::mass_properties(&shell).volume - 1.0 / 6.0).abs() < 1e-15);
        // without the sliver the shell is open: defective, with the hole named
        let mut open = m.clone();
        open.triangles.pop();
        let r = triage(&open, &TriageRules::default());
        assert!(r.reason.contains("3 boundary edges"), "{}", r.reason);
    }

    #[test]
    fn invalid_or_empty_meshes_are_defective_not_panics() {
        let bad = Mesh { positions: vec![[0.0; 3], [1.0, 0.0, 0.0]], triangles: vec![[0, 1, 5]] };
        let r = triage(&bad, &TriageRules::default());
        assert_eq!(r.verdict, Verdict::Defective);
        assert!(r.reason.contains("indexes past the 2 vertices"), "{}", r.reason);
        assert!(outer_shell(&bad, &TriageRules::default()).is_err());
        let r = triage(&Mesh::default(), &TriageRules::default());
        assert!(r.reason.contains("no triangles"), "{}", r.reason);
        let only_degenerate = Mesh { positions: vec![[0.0; 3], [1.0, 0.0, 0.0]], triangles: vec![[0, 1, 0]] };
        let r = triage(&only_degenerate, &TriageRules::default());
        assert!(r.reason.contains("all 1 faces are degenerate"), "{}", r.reason);
        assert_eq!(r.count(PartKind::DegenerateFaces), 1);
    }
}
