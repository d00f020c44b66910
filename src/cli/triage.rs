//! `shgrain triage`: per mesh, its topology counts, orientation, set-aside parts and the
//! usable/defective verdict, as one CSV row; then the thesis Table 2.1 summary.

use crate::io::mesh::{read_mesh_with, ReadOptions};
use crate::mesh::triage::{triage, PartKind, TriageReport, TriageRules, Verdict};
use clap::Args;
use std::path::PathBuf;

/// Arguments of `shgrain triage`.
#[derive(Args, Debug)]
pub struct TriageArgs {
    /// Mesh files (.stl, .obj, .ply, .gltf, .glb).
    #[arg(required = true)]
    pub meshes: Vec<PathBuf>,
    /// Output CSV: one row per mesh that could be read.
    #[arg(short, long)]
    pub output: PathBuf,
    /// A set-aside closed body above this fraction of the shell volume makes the mesh
    /// defective ("several large bodies").
    #[arg(long, default_value_t = TriageRules::default().max_extra_body_fraction)]
    pub max_extra_body_fraction: f64,
    /// Accept an outer shell with holes (boundary edges).
    #[arg(long)]
    pub allow_open_shell: bool,
    /// Accept non-manifold edges on the outer shell.
    #[arg(long)]
    pub allow_non_manifold_shell: bool,
    /// Count an inside-out shell as defective instead of turning it outward.
    #[arg(long)]
    pub no_turn_outward: bool,
    /// Fan-triangulate polygons of OBJ/PLY files instead of refusing the file.
    #[arg(long)]
    pub triangulate_polygons: bool,
}

/// The CSV header of `shgrain triage`.
pub const HEADER: [&str; 18] = [
    "name",
    "vertices",
    "faces",
    "boundary_edges",
    "non_manifold_edges",
    "degenerate_faces",
    "components",
    "vertex_components",
    "consistent",
    "outward",
    "shell_faces",
    "shell_volume",
    "cavities",
    "loose_fragments",
    "suspended_pieces",
    "degenerate_pieces",
    "verdict",
    "reason",
];

/// The CSV row of one report (columns as [`HEADER`]).
pub fn row(name: &str, r: &TriageReport, fans: usize) -> Vec<String> {
    let mut reason = r.reason.clone();
    if fans > 0 {
        reason = format!("{fans} polygons fan-triangulated; {reason}");
    }
    vec![
        name.to_string(),
        r.vertices.to_string(),
        r.faces.to_string(),
        r.boundary_edges.to_string(),
        r.non_manifold_edges.to_string(),
        r.degenerate_faces.to_string(),
        r.components.to_string(),
        r.vertex_components.to_string(),
        r.consistent.to_string(),
        r.outward.to_string(),
        r.shell.len().to_string(),
        format!("{:e}", r.shell_volume),
        r.count(PartKind::Cavity).to_string(),
        r.count(PartKind::LooseFragment).to_string(),
        r.count(PartKind::SuspendedTriangles).to_string(),
        r.count(PartKind::DegenerateFaces).to_string(),
        match r.verdict {
            Verdict::Usable => "usable".into(),
            Verdict::Defective => "defective".into(),
        },
        reason,
    ]
}

/// Runs `shgrain triage`; returns the exit code (1 if any file could not be read or the CSV
/// could not be written, 0 otherwise: a defective verdict is a result, not a failure).
pub fn run(a: TriageArgs) -> i32 {
    let rules = TriageRules {
        max_extra_body_fraction: a.max_extra_body_fraction,
        allow_open_shell: a.allow_open_shell,
        allow_non_manifold_shell: a.allow_non_manifold_shell,
        turn_outward: !a.no_turn_outward,
        ..TriageRules::default()
    };
    let opts = ReadOptions { triangulate_polygons: a.triangulate_polygons };
    let out = crate::cli::batch::run_batch(
        &a.meshes,
        |p| p.display().to_string(),
        |p| {
            let r = read_mesh_with(p, &opts)?;
            Ok((triage(&r.mesh, &rules), r.fan_triangulated))
        },
    );
    let mut csv_bytes = Vec::new();
    {
        let mut w = csv::Writer::from_writer(&mut csv_bytes);
        let mut res = w.write_record(HEADER);
        for (n, (r, fans)) in &out.ok {
            res = res.and_then(|_| w.write_record(row(n, r, *fans)));
        }
        if let Err(e) = res.and_then(|_| w.flush().map_err(csv::Error::from)) {
            eprintln!("shgrain triage: {e}");
            return 1;
        }
    }
    let p = &a.output;
    let wrote = crate::io::atomic::write_atomic(p, |w| w.write_all(&csv_bytes).map_err(|e| crate::Error::io(p, e)));
    let usable = out.ok.iter().filter(|(_, (r, _))| r.verdict == Verdict::Usable).count();
    let defective = out.ok.len() - usable;
    println!("|           | meshes |");
    println!("| :-------- | -----: |");
    println!("| usable    | {usable:>6} |");
    println!("| defective | {defective:>6} |");
    if !out.failed.is_empty() {
        println!("| unreadable| {:>6} |", out.failed.len());
    }
    println!("| total     | {:>6} |", a.meshes.len());
    for (n, (r, _)) in &out.ok {
        if r.verdict == Verdict::Defective {
            println!("defective: {n}: {}", r.reason);
        }
    }
    let mut code = crate::cli::batch::report_failures("shgrain triage", &out);
    if let Err(e) = wrote {
        eprintln!("shgrain triage: {e}");
        code = 1;
    }
    code
}
