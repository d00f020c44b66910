// OpenMesh oracle for tests/ffi: reads each mesh file with OpenMesh 9.0 and prints one JSON
// line with OpenMesh's numbers ("om") beside shgrain's, computed through the C++ side
// (shgrain.hpp) on the mesh OpenMesh read ("shg").
//
// OpenMesh 9.0 has no area/volume/curvature API, only per-element pieces, so:
//   area   = sum of calc_sector_area over one halfedge of each face;
//   volume = sum of signed tetrahedra p0 . (p1 x p2) / 6 from the origin;
//   boundary edges = edges with is_boundary();
//   per-vertex curvature from OpenMesh's pieces (written to argv[2*k+2] as TSV
//   "x y z A K H" when a path is given): Gaussian K = (2 pi - sum of calc_sector_angle) / A,
//   mean H = sum over incident edges of |e| * calc_dihedral_angle(e) / (4 A), with the
//   barycentric area A = (sum of incident face areas) / 3; boundary vertices are skipped.
//
// Usage: openmesh_oracle MESH CURV_TSV|- [MESH CURV_TSV|- ...]
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include "shgrain.hpp"

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

struct Traits : public OpenMesh::DefaultTraits {
    typedef OpenMesh::Vec3d Point;
    typedef OpenMesh::Vec3d Normal;
};
typedef OpenMesh::TriMesh_ArrayKernelT<Traits> TriMesh;

static int oracle(const std::string& path, const std::string& curv_path) {
    TriMesh mesh;
    if (!OpenMesh::IO::read_mesh(mesh, path)) {
        std::fprintf(stderr, "OpenMesh cannot read %s\n", path.c_str());
        return 1;
    }
    // OpenMesh's numbers.
    double area = 0.0, volume = 0.0;
    std::vector<double> positions;
    std::vector<std::uint32_t> triangles;
    for (auto vh : mesh.vertices()) {
        const auto& p = mesh.point(vh);
        positions.insert(positions.end(), {p[0], p[1], p[2]});
    }
    for (auto fh : mesh.faces()) {
        area += mesh.calc_sector_area(mesh.halfedge_handle(fh));
        std::vector<TriMesh::Point> q;
        for (auto fv : mesh.fv_range(fh)) {
            q.push_back(mesh.point(fv));
            triangles.push_back(static_cast<std::uint32_t>(fv.idx()));
        }
        volume += OpenMesh::dot(q[0], OpenMesh::cross(q[1], q[2])) / 6.0;
    }
    std::size_t boundary_edges = 0;
    for (auto eh : mesh.edges())
        if (mesh.is_boundary(eh)) boundary_edges++;

    // shgrain's numbers on the same vertices and faces, through the C++ layer.
    shg::Mesh ours(positions, triangles);
    shg::Measures m = ours.measures();
    // shgrain's own reading of the file (exact welding) and its triage.
    shg::Mesh file = shg::Mesh::read(path);
    shg_triage_counts tc = shg::Triage(file).counts();
    shg_triage_counts tom = shg::Triage(ours).counts();

    // Per-vertex curvature from OpenMesh's pieces.
    if (curv_path != "-") {
        std::FILE* f = std::fopen(curv_path.c_str(), "w");
        if (!f) return 1;
        for (auto vh : mesh.vertices()) {
            if (mesh.is_boundary(vh) || mesh.valence(vh) < 3) continue;
            double angles = 0.0, a = 0.0, hsum = 0.0;
            for (auto heh : mesh.vih_range(vh)) {  // incoming halfedges: sector at vh
                if (mesh.is_boundary(heh)) continue;
                angles += mesh.calc_sector_angle(heh);
                a += mesh.calc_sector_area(heh) / 3.0;
            }
            for (auto heh : mesh.voh_range(vh))
                hsum += mesh.calc_edge_length(heh) * mesh.calc_dihedral_angle(heh);
            const auto& p = mesh.point(vh);
            std::fprintf(f, "%.17g %.17g %.17g %.17g %.17g %.17g\n", p[0], p[1], p[2], a, (2.0 * M_PI - angles) / a,
                         hsum / (4.0 * a));
        }
        std::fclose(f);
    }
    std::printf(
        "{\"file\":\"%s\",\"om\":{\"n_vertices\":%zu,\"n_faces\":%zu,\"boundary_edges\":%zu,\"area\":%.17g,"
        "\"volume\":%.17g},\"shg\":{\"n_vertices\":%zu,\"n_faces\":%zu,\"area\":%.17g,\"volume\":%.17g,"
        "\"centroid\":[%.17g,%.17g,%.17g],\"boundary_edges\":%zu},"
        "\"shg_file\":{\"n_vertices\":%zu,\"n_faces\":%zu,\"boundary_edges\":%zu,\"non_manifold_edges\":%zu,"
        "\"degenerate_faces\":%zu,\"area\":%.17g,\"volume\":%.17g}}\n",
        path.c_str(), mesh.n_vertices(), mesh.n_faces(), boundary_edges, area, volume, ours.vertex_count(),
        ours.face_count(), m.area, m.volume, m.centroid[0], m.centroid[1], m.centroid[2], tom.boundary_edges,
        file.vertex_count(), file.face_count(), tc.boundary_edges, tc.non_manifold_edges, tc.degenerate_faces,
        file.measures().area, file.measures().volume);
    return 0;
}

int main(int argc, char** argv) {
    if (argc < 3 || argc % 2 == 0) {
        std::fprintf(stderr, "usage: %s MESH CURV_TSV|- [MESH CURV_TSV|- ...]\n", argv[0]);
        return 2;
    }
    try {
        shg::require_abi();
        for (int k = 1; k + 1 < argc; k += 2)
            if (oracle(argv[k], argv[k + 1]) != 0) return 1;
    } catch (const shg::Error& e) {
        std::fprintf(stderr, "shgrain: %s\n", e.what());
        return 1;
    }
    return 0;
}
