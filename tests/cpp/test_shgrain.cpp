// Test of the C++ layer (cpp/include/shgrain.hpp): ownership, std::vector outputs and
// exceptions carrying the status and the library's message. Prints "N passed, M failed".
#include "shgrain.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <utility>

#include <unistd.h>

static int passed = 0, failed = 0;
#define CHECK(cond)                                                         \
    do {                                                                    \
        if (cond) {                                                         \
            passed++;                                                       \
        } else {                                                            \
            failed++;                                                       \
            std::fprintf(stderr, "FAIL %s:%d: %s\n", __FILE__, __LINE__, #cond); \
        }                                                                   \
    } while (0)

template <class F>
static bool throws(F f, shg_status want, const char* needle) {
    try {
        f();
    } catch (const shg::Error& e) {
        bool ok = e.status() == want && std::string(e.what()).find(needle) != std::string::npos;
        if (!ok) std::fprintf(stderr, "exception: %s\n", e.what());
        return ok;
    }
    return false;
}

int main() {
    shg::require_abi();
    CHECK(shg::version() == shg_version());

    // Mesh: construction, copies out, move semantics, errors.
    const std::vector<double> p = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1};
    const std::vector<std::uint32_t> t = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                                          1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7};
    shg::Mesh cube(p, t);
    CHECK(cube.positions() == p && cube.triangles() == t);
    CHECK(std::fabs(cube.measures().volume - 1.0) < 1e-15);
    shg::Mesh moved = std::move(cube);
    CHECK(cube.get() == nullptr && moved.vertex_count() == 8);
    shg::Mesh copy = moved.clone();
    copy.transform({1, 0, 0, 0, 1, 0, 0, 0, 1}, {5, 0, 0});
    CHECK(std::fabs(copy.measures().centroid[0] - 5.5) < 1e-14 && std::fabs(moved.measures().centroid[0] - 0.5) < 1e-14);
    CHECK(throws([&] { shg::Mesh(p, {0, 1, 8}); }, SHG_ERR_MESH, "triangle 0"));
    CHECK(throws([&] { shg::Mesh(p, {0, 1}); }, SHG_ERR_BAD_SIZE, "3 numbers"));
    CHECK(throws([&] { shg::Mesh::geodesic_sphere(0); }, SHG_ERR_PARAM, "n = 0"));

    // Frame and fit of an ellipsoid 1 x 1.5 x 2.
    shg::Mesh e = shg::Mesh::geodesic_sphere(12);
    e.transform({1, 0, 0, 0, 1.5, 0, 0, 0, 2}, {1, 2, 3});
    shg_frame f = e.principal_frame();
    CHECK(std::fabs(f.semi_axes[2] - 2.0) < 0.01 && std::fabs(f.centroid[2] - 3.0) < 1e-12);
    CHECK(std::fabs(e.to_frame(f).measures().centroid[0]) < 1e-12);
    shg::Fitter fitter(shg::FitOptions().lmax(6).gauss_legendre(2.5));
    shg::Fit fit = fitter.fit(e);
    CHECK(fit.ray_count() == fitter.ray_count() && fit.miss_fraction() == 0.0);
    shg::Coeffs c = fit.coeffs();
    CHECK(c.lmax() == 6 && c.size() == 49 && c.values().size() == 49 && c.frame() == SHG_FRAME_PRINCIPAL);
    CHECK(c.conventions_json().find("real-orthonormal") != std::string::npos);
    CHECK(c.lanczos(2).values()[0] == c.values()[0]);
    CHECK(throws([&] { c.lanczos(2).lanczos(2); }, SHG_ERR_MISMATCH, "already filtered"));
    CHECK(throws([&] { shg::Fitter(shg::FitOptions().lmax(4).lanczos(9)); }, SHG_ERR_PARAM, "Lanczos"));
    CHECK(throws([&] { shg::FitOptions().lmax(500); }, SHG_ERR_PARAM, "lmax"));
    shg::Mesh flipped(p, {0, 1, 2, 0, 2, 3, 4, 6, 5, 4, 7, 6, 0, 5, 1, 0, 4, 5, 1, 6, 2, 1, 5, 6, 2, 7, 3, 2, 6, 7, 3, 4, 0, 3, 7, 4});
    CHECK(throws([&] { shg::fit(flipped); }, SHG_ERR_MESH, "mesh"));

    // Triage and the outer shell.
    shg::Triage tr(moved);
    CHECK(tr.usable() && tr.counts().faces == 12 && tr.shell_faces().size() == 12);
    shg_triage_rules rules = shg::Triage::default_rules();
    rules.allow_open_shell = 7;
    CHECK(throws([&] { shg::Triage(moved, &rules); }, SHG_ERR_PARAM, "allow_open_shell"));
    shg::Mesh open(p, std::vector<std::uint32_t>(t.begin(), t.end() - 3));
    CHECK(!shg::Triage(open).usable() && !shg::Triage(open).reason().empty());
    CHECK(throws([&] { open.outer_shell(); }, SHG_ERR_MESH, "defective"));
    CHECK(flipped.outer_shell().measures().volume > 0.999);
    CHECK(throws([&] { shg::Mesh::read("/nonexistent/x.stl"); }, SHG_ERR_IO, "/nonexistent/x.stl"));

    // Descriptors of both representations agree on the volume of the fitted ellipsoid.
    shg_descriptors dm = e.descriptors(), ds = c.descriptors();
    CHECK(dm.repr == SHG_REPR_MESH && ds.repr == SHG_REPR_SH && std::fabs(ds.volume / dm.volume - 1.0) < 0.02);
    CHECK(throws([&] { open.descriptors(); }, SHG_ERR_MESH, "mesh"));

    // .anm round trip and reconstruction.
    shg::Coeffs back = shg::Coeffs::from_anm(c.to_anm());
    CHECK(std::fabs(back.values()[6] - c.values()[6]) < 1e-10);
    CHECK(throws([&] { shg::Coeffs::from_anm("0 0 x 0\n"); }, SHG_ERR_PARSE, "<memory>:1"));
    CHECK(throws([&] { shg::Coeffs::read_anm("/nonexistent/g.anm"); }, SHG_ERR_IO, "/nonexistent/g.anm"));
    shg::Mesh surface = c.reconstruct(10);
    CHECK(surface.face_count() == 2000);
    CHECK(std::fabs(surface.measures().volume / e.measures().volume - 1.0) < 0.01);
    std::vector<double> r = c.eval({0.0, 1.0}, {0.0, 1.5});
    CHECK(r.size() == 2 && std::fabs(r[0] - 2.0) < 0.02);  // along local z (the longest axis)
    CHECK(throws([&] { c.eval({0.0}, {}); }, SHG_ERR_BAD_SIZE, "differ"));
    CHECK(throws([&] { shg::Coeffs({1, 2}, SHG_FRAME_INPUT); }, SHG_ERR_BAD_SIZE, "(lmax+1)^2"));

    // Populations and models: twelve fitted ellipsoids, a Gaussian model, sampling by seed.
    char tmpl[] = "/tmp/shg-cpp-test-XXXXXX";
    const std::string dir = mkdtemp(tmpl);
    shg::Population pop;
    CHECK(pop.size() == 0);
    for (int i = 0; i < 12; ++i) {
        shg::Mesh g = shg::Mesh::geodesic_sphere(6);
        const double s = 1.0 + 0.05 * i, q = 1.0 + 0.03 * ((i * 7) % 5);
        g.transform({s, 0, 0, 0, s * q, 0, 0, 0, 1.6 + 0.02 * ((i * 5) % 7)}, {0, 0, 0});
        pop.push("g" + std::to_string(i), shg::fit(g, shg::FitOptions().lmax(4)).coeffs());
    }
    CHECK(pop.size() == 12 && pop.name(3) == "g3" && pop.coeffs(3).lmax() == 4);
    CHECK(throws([&] { pop.coeffs(12); }, SHG_ERR_PARAM, "12"));
    CHECK(throws([&] { pop.push("a,b", c); }, SHG_ERR_PARAM, "name"));
    CHECK(throws([&] { pop.push("lmax6", c); }, SHG_ERR_MISMATCH, "lmax"));
    pop.write(dir + "/pop.csv");
    shg::Population again = shg::Population::read(dir + "/pop.csv");
    CHECK(again.size() == 12 && again.name(11) == "g11" && again.coeffs(5).values() == pop.coeffs(5).values());
    CHECK(throws([&] { shg::Population::read(dir + "/none.csv"); }, SHG_ERR_IO, "none.csv"));
    shg::Model model(pop, shg::ModelOptions().kind(SHG_MODEL_GAUSSIAN).components(2).seed(3));
    CHECK(model.lmax() == 4 && model.component_count() == 2);
    shg::Population v1 = model.sample(3, 7), v2 = model.sample(3, 7), v3 = model.sample(3, 8);
    CHECK(v1.size() == 3 && v1.name(0) == "virtual_0" && v1.coeffs(2).size() == 25);
    CHECK(v1.coeffs(1).values() == v2.coeffs(1).values() && v1.coeffs(1).values() != v3.coeffs(1).values());
    CHECK(throws([&] { model.sample(0, 1); }, SHG_ERR_EMPTY, ""));
    model.write(dir + "/model.json");
    shg::Model read = shg::Model::read(dir + "/model.json");
    CHECK(read.to_json() == model.to_json() && read.sample(3, 7).coeffs(2).values() == v1.coeffs(2).values());
    CHECK(shg::Model::parse(model.to_json()).component_count() == 2);
    CHECK(throws([&] { shg::Model::parse("{"); }, SHG_ERR_PARSE, ""));
    CHECK(throws([&] { shg::Model::read(dir + "/none.json"); }, SHG_ERR_IO, "none.json"));
    CHECK(throws([&] { shg::ModelOptions().kind(99); }, SHG_ERR_PARAM, ""));
    CHECK(throws([&] { shg::Model{shg::Population()}; }, SHG_ERR_EMPTY, ""));

    // Clumps of the ellipsoid (centred at 1, 2, 3): counts, frames, quality, the file.
    shg::Clump clump(e, shg::ClumpOptions().spheres(5).voxels(24).method(SHG_CLUMP_EDT));
    CHECK(clump.sphere_count() == 5 && clump.spheres().size() == 20);
    const std::vector<double> local = clump.spheres(), world = clump.spheres(true);
    CHECK(local[3] == world[3] && std::fabs(world[2] - 3.0) < 2.0 && std::fabs(local[2]) < 2.0);
    const shg::ClumpQuality cq = clump.quality();
    CHECK(cq.n_spheres == 5 && cq.r_min <= cq.r_max && std::fabs(cq.volume_error) < 1.0);
    clump.write(dir + "/clump.txt");
    std::ifstream in(dir + "/clump.txt");
    std::string line;
    int lines = 0;
    while (std::getline(in, line))
        lines += line.empty() ? 0 : 1;
    CHECK(lines == 5);
    shg::Clump moved_clump = std::move(clump);
    CHECK(clump.get() == nullptr && moved_clump.sphere_count() == 5);
    CHECK(throws([&] { shg::Clump(e, shg::ClumpOptions().voxels(2)); }, SHG_ERR_PARAM, "voxels"));
    CHECK(throws([&] { shg::Clump{open}; }, SHG_ERR_MESH, ""));
    CHECK(throws([&] { moved_clump.write("/nonexistent/c.txt"); }, SHG_ERR_IO, "/nonexistent/"));
    for (const char* f : {"/pop.csv", "/pop.csv.json", "/model.json", "/clump.txt"})
        std::remove((dir + f).c_str());
    rmdir(dir.c_str());

    std::printf("%d passed, %d failed\n", passed, failed);
    return failed == 0 ? 0 : 1;
}
