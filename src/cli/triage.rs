//! `shgrain triage`: per mesh, its topology counts, orientation, set-aside parts and the
//! usable/defective verdict, as one CSV row; then the thesis Table 2.1 summary.

use super::batch::{check_unique, csv_output, BatchFlags, Run};
use super::common::Outcome;
use crate::io::mesh::{read_mesh_with, ReadOptions};
use crate::mesh::triage::{triage, PartKind, TriageReport, TriageRules, Verdict};
use clap::Args;
use std::path::PathBuf;

/// Arguments of `shgrain triage`.
#[derive(Args, Debug, Clone)]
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
    /// Sharding and resuming.
    #[command(flatten)]
    pub batch: BatchFlags,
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
pub fn run(a: TriageArgs) -> Outcome {
    let rules = TriageRules {
        max_extra_body_fraction: a.max_extra_body_fraction,
        allow_open_shell: a.allow_open_shell,
        allow_non_manifold_shell: a.allow_non_manifold_shell,
        turn_outward: !a.no_turn_outward,
        ..TriageRules::default()
    };
    let opts = ReadOptions { triangulate_polygons: a.triangulate_polygons };
    check_unique(a.meshes.iter().map(|p| (p.display().to_string(), p.display().to_string())))?;
    let mut v = a.clone();
    v.output = PathBuf::new();
    v.batch = BatchFlags::default();
    let run = Run::start("triage", &format!("{v:?}"), &a.output, &a.batch, a.meshes.len(), &[])?;
    // per mesh: the CSV line, the verdict and its reason
    let out = run.batch(
        &a.meshes,
        |p| p.display().to_string(),
        |p| {
            let r = read_mesh_with(p, &opts)?;
            let rep = triage(&r.mesh, &rules);
            let line = csv_line(&row(&p.display().to_string(), &rep, r.fan_triangulated))?;
            Ok(vec![line, if rep.verdict == Verdict::Usable { "usable".into() } else { "defective".into() }, rep.reason.clone()])
        },
    );
    let header = csv_line(&HEADER.map(String::from))?;
    let p = &a.output;
    let wrote = super::batch::write_csv(p, &header, |w| {
        run.for_each_done(|_, parts| w.write_all(parts[0].as_bytes()).map_err(|e| crate::Error::io(p, e)))
    });
    let mut usable = 0;
    let mut defective = Vec::new();
    let counted = run.for_each_done(|k, parts| {
        if parts[1] == "usable" {
            usable += 1;
        } else {
            defective.push(format!("defective: {}: {}", a.meshes[k].display(), parts[2]));
        }
        Ok(())
    });
    println!("|           | meshes |");
    println!("| :-------- | -----: |");
    println!("| usable    | {usable:>6} |");
    println!("| defective | {:>6} |", defective.len());
    if !out.failed.is_empty() {
        println!("| unreadable| {:>6} |", out.failed.len());
    }
    println!("| total     | {:>6} |", run.range().len());
    for d in &defective {
        println!("{d}");
    }
    let finished = out.report("triage");
    wrote.and_then(|d| counted.map(|_| d)).and_then(|d| run.finish(vec![csv_output("output", "csv", p, d)]))?;
    Ok(finished)
}

/// One CSV record as the `csv` crate writes it (quoting as needed, `\n`-terminated).
fn csv_line(fields: &[String]) -> crate::Result<String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(fields).map_err(|e| crate::Error::Parse(e.to_string()))?;
    let bytes = w.into_inner().map_err(|e| crate::Error::Parse(e.to_string()))?;
    Ok(String::from_utf8(bytes).expect("the fields are UTF-8"))
}
