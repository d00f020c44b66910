//! Mesh input/output and triage: round trips of every format, bad input, the shared stones,
//! and the `triage` command on a batch with bad files.

use crate::common::{shared_data, shgrain_bin};
use shgrain::io::mesh::{read_mesh, read_mesh_with, write_mesh, ReadOptions};
use shgrain::mesh::mass::mass_properties;
use shgrain::mesh::topology::EdgeTable;
use shgrain::mesh::triage::{outer_shell, triage, PartKind, TriageRules, Verdict};
use shgrain::mesh::weld::weld_exact;
use shgrain::Mesh;
use std::path::Path;

/// Expected triage of each shared stone (from `../shared/data/README.md`): inside-out,
/// extra bodies (cavities + fragments), suspended degenerate 2-triangle pieces, whether it
/// has degenerate faces and non-manifold edges.
const STONES: [(usize, bool, usize, usize, bool); 5] = [
    (1, true, 14, 1, true),
    (2, false, 3, 0, false),
    (3, true, 3, 0, false),
    (4, false, 0, 2, true),
    (5, false, 0, 2, true),
];

#[test]
fn stones_triage_matches_their_known_defects() {
    let Some(dir) = shared_data("stones") else { return };
    let rules = TriageRules::default();
    for (k, inside_out, extra, pieces, degenerate) in STONES {
        let path = dir.join(format!("stone-{k}.stl"));
        let r = read_mesh_with(&path, &ReadOptions::default()).unwrap();
        assert!(r.binary_stl, "stone {k}: the COLOR= header must not make it ASCII");
        let m = r.mesh;
        let rep = triage(&m, &rules);
        let ctx = format!("stone {k}: {rep:?}").chars().take(600).collect::<String>();
        assert_eq!(rep.verdict, Verdict::Usable, "{ctx}");
        assert_eq!(!rep.outward, inside_out, "{ctx}");
        let bodies = rep.count(PartKind::Cavity) + rep.count(PartKind::LooseFragment);
        assert_eq!(bodies, extra, "stone {k} extra bodies: {}", rep.set_aside_summary());
        assert_eq!(rep.count(PartKind::SuspendedTriangles), 0, "stone {k}: {}", rep.set_aside_summary());
        let deg_pieces: Vec<_> = rep.set_aside.iter().filter(|p| p.kind == PartKind::DegenerateFaces).collect();
        assert_eq!(deg_pieces.len(), pieces, "stone {k}: {}", rep.set_aside_summary());
        assert!(deg_pieces.iter().all(|p| p.faces.len() == 2), "stone {k}: 2-triangle pieces");
        assert_eq!(rep.degenerate_faces > 0, degenerate, "{ctx}");
        assert_eq!(rep.degenerate_faces, 2 * pieces, "{ctx}");
        assert_eq!(rep.non_manifold_edges > 0, degenerate, "{ctx}");
        assert_eq!(rep.boundary_edges, 0, "{ctx}");
        assert_eq!(rep.components, 1 + extra, "{ctx}");
        // extras are small (README: 0.03-4% of the volume)
        for p in &rep.set_aside {
            assert!(p.volume.abs() < 0.05 * rep.shell_volume.abs(), "stone {k}: {p:?}");
        }
        // the outer shell: closed, manifold, consistent, outward, the largest body
        let (shell, _) = outer_shell(&m, &rules).unwrap();
        let t = EdgeTable::new(&shell, |_| true);
        assert_eq!((t.n_boundary(), t.n_non_manifold(), t.n_inconsistent()), (0, 0, 0), "stone {k} shell");
        let v = mass_properties(&shell).volume;
        assert!(v > 0.0, "stone {k}: shell volume {v}");
        assert!((v - rep.shell_volume.abs()).abs() <= 1e-12 * v, "stone {k}: {v} vs {}", rep.shell_volume);
        let set_aside_faces: usize = rep.set_aside.iter().map(|p| p.faces.len()).sum();
        assert_eq!(shell.triangles.len() + set_aside_faces, m.triangles.len(), "stone {k}: every face accounted for");
        eprintln!(
            "stone {k}: {} faces, shell {} faces, volume {:.6e} m³, set aside: {}",
            m.triangles.len(),
            shell.triangles.len(),
            v,
            rep.set_aside_summary()
        );
    }
}
