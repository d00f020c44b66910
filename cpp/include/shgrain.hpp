// shgrain.hpp: a thin RAII C++17 layer over the shgrain C ABI (shgrain.h).
//
// Header-only; link with -lshgrain. Classes own one handle each (move-only; `clone()` copies),
// every failing call throws shg::Error carrying the status and the library's message, and
// variable-size results come back as std::vector / std::string. No Rust types leak through:
// the MeshLab filter and any other C++ host depend only on the C ABI.
#ifndef SHGRAIN_HPP
#define SHGRAIN_HPP

#include "shgrain.h"

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace shg {

/// The message of the last failed call on this thread.
inline std::string last_error() {
    std::size_t need = shg_last_error(nullptr, 0);
    std::string s(need, '\0');
    shg_last_error(&s[0], s.size());
    s.resize(need - 1);
    return s;
}

/// A failed call: the status number and the library's message.
class Error : public std::runtime_error {
public:
    Error(shg_status status, const std::string& message)
        : std::runtime_error(std::string(shg_status_name(status)) + ": " + message), status_(status) {}
    /// The status number (SHG_ERR_*).
    shg_status status() const noexcept { return status_; }

private:
    shg_status status_;
};

/// Throws shg::Error unless `s` is SHG_OK.
inline void check(shg_status s) {
    if (s != SHG_OK) throw Error(s, last_error());
}

/// The runtime version string ("MAJOR.MINOR.PATCH").
inline std::string version() { return shg_version(); }

/// Throws unless the loaded library has the ABI number this header was compiled with.
inline void require_abi() {
    if (shg_abi_version() != SHG_ABI_VERSION)
        throw Error(SHG_ERR_MISMATCH, "libshgrain ABI " + std::to_string(shg_abi_version()) +
                                          " but the header is ABI " + std::to_string(SHG_ABI_VERSION));
}

/* ---- the library's tables (hosts list these; they keep no copies) ----------------------- */

/// The descriptor columns of `shgrain describe` (its CSV header after `name,repr`), in order.
inline std::vector<std::string> descriptor_names() {
    std::vector<std::string> v;
    for (std::size_t i = 0; i < shg_descriptor_count(); ++i) v.emplace_back(shg_descriptor_name(i));
    return v;
}

/// The unit of each descriptor column ("1", "length", "length^3", "1/length", ...), in order.
inline std::vector<std::string> descriptor_units() {
    std::vector<std::string> v;
    for (std::size_t i = 0; i < shg_descriptor_count(); ++i) v.emplace_back(shg_descriptor_unit(i));
    return v;
}

/// The values of `d` in the order of descriptor_names(), as `shgrain describe` writes its row.
inline std::vector<double> descriptor_values(const shg_descriptors& d) {
    std::vector<double> v(shg_descriptor_count());
    check(shg_descriptors_values(&d, v.data(), v.size()));
    return v;
}

/// The DEM format names of `shgrain export-dem --format`; entry i has code i (SHG_DEM_*).
inline std::vector<std::string> dem_format_names() {
    std::vector<std::string> v;
    for (std::size_t i = 0; i < shg_dem_format_count(); ++i) v.emplace_back(shg_dem_format_name(uint32_t(i)));
    return v;
}

/// A point of `frame` in world coordinates (the library's Frame::to_world).
inline std::array<double, 3> to_world(const shg_frame& frame, const std::array<double, 3>& q) {
    std::array<double, 3> p{};
    check(shg_frame_to_world(&frame, q.data(), p.data()));
    return p;
}

/// SH descriptors computed in `frame` with their centroid and inscribed centre in world
/// coordinates (as `shgrain describe` reports a fitted mesh's SH row).
inline shg_descriptors to_world(const shg_frame& frame, shg_descriptors d) {
    check(shg_descriptors_to_world(&d, &frame));
    return d;
}

namespace detail {
/// Takes ownership of a shg_string and returns its text.
inline std::string take(shg_string* s) {
    std::string out(shg_string_len(s) + 1, '\0');
    shg_status st = shg_string_copy_into(s, &out[0], out.size());
    shg_string_free(s);
    check(st);
    out.resize(out.size() - 1);
    return out;
}

/// Move-only owner of a handle released by `Free`.
template <class T, void (*Free)(T*)>
class Handle {
public:
    explicit Handle(T* h = nullptr) noexcept : h_(h) {}
    Handle(Handle&& o) noexcept : h_(std::exchange(o.h_, nullptr)) {}
    Handle& operator=(Handle&& o) noexcept {
        if (this != &o) {
            Free(h_);
            h_ = std::exchange(o.h_, nullptr);
        }
        return *this;
    }
    Handle(const Handle&) = delete;
    Handle& operator=(const Handle&) = delete;
    ~Handle() { Free(h_); }
    /// The C handle (still owned by this object).
    T* get() const noexcept { return h_; }
    /// Gives up ownership.
    T* release() noexcept { return std::exchange(h_, nullptr); }

private:
    T* h_;
};
}  // namespace detail

/// Exact area, signed volume, centroid, inertia and second moments (shg_measures).
using Measures = shg_measures;

/// A triangle mesh: positions (x0,y0,z0,x1,...) and triangles (a0,b0,c0,...), CCW outward.
class Mesh : public detail::Handle<shg_mesh, shg_mesh_free> {
public:
    /// Takes ownership of a C handle.
    explicit Mesh(shg_mesh* h) noexcept : Handle(h) {}
    /// A mesh from flat arrays (sizes must be multiples of 3).
    Mesh(const std::vector<double>& positions, const std::vector<std::uint32_t>& triangles)
        : Handle(make(positions, triangles)) {}

    /// A geodesic unit sphere with 20 n^2 triangles.
    static Mesh geodesic_sphere(std::size_t n) {
        shg_mesh* m = nullptr;
        check(shg_mesh_new_geodesic_sphere(n, &m));
        return Mesh(m);
    }
    /// Reads a mesh file (STL, OBJ, PLY, glTF/GLB by extension), welded exactly.
    static Mesh read(const std::string& path) {
        shg_mesh* m = nullptr;
        check(shg_mesh_read(path.c_str(), &m));
        return Mesh(m);
    }
    /// Writes a mesh file (format by extension), atomically.
    void write(const std::string& path) const { check(shg_mesh_write(get(), path.c_str())); }
    /// The outer closed shell, turned outward (`rules` NULL: defaults); throws when defective.
    Mesh outer_shell(const shg_triage_rules* rules = nullptr) const {
        shg_mesh* m = nullptr;
        check(shg_mesh_outer_shell(get(), rules, &m));
        return Mesh(m);
    }
    /// A copy.
    Mesh clone() const {
        shg_mesh* m = nullptr;
        check(shg_mesh_clone(get(), &m));
        return Mesh(m);
    }
    std::size_t vertex_count() const noexcept { return shg_mesh_vertex_count(get()); }
    std::size_t face_count() const noexcept { return shg_mesh_face_count(get()); }
    /// Positions, 3 per vertex.
    std::vector<double> positions() const {
        std::vector<double> p(3 * vertex_count());
        check(shg_mesh_copy_positions(get(), p.data(), p.size()));
        return p;
    }
    /// Triangles, 3 indices per face.
    std::vector<std::uint32_t> triangles() const {
        std::vector<std::uint32_t> t(3 * face_count());
        check(shg_mesh_copy_triangles(get(), t.data(), t.size()));
        return t;
    }
    /// Exact measures (meaningful for a closed mesh).
    Measures measures() const {
        Measures m{};
        check(shg_mesh_measures(get(), &m));
        return m;
    }
    /// p -> R p + t (R row-major).
    void transform(const std::array<double, 9>& r, const std::array<double, 3>& t) {
        check(shg_mesh_transform(get(), r.data(), t.data()));
    }
    /// Shape descriptors of the mesh (closed, outward).
    shg_descriptors descriptors() const {
        shg_descriptors d{};
        check(shg_mesh_descriptors(get(), &d));
        return d;
    }
    /// The principal frame (closed, outward mesh).
    shg_frame principal_frame() const {
        shg_frame f{};
        check(shg_mesh_principal_frame(get(), &f));
        return f;
    }
    /// A copy moved into `frame` (p -> R (p - centroid)).
    Mesh to_frame(const shg_frame& frame) const {
        shg_mesh* m = nullptr;
        check(shg_mesh_to_frame(get(), &frame, &m));
        return Mesh(m);
    }

private:
    static shg_mesh* make(const std::vector<double>& p, const std::vector<std::uint32_t>& t) {
        if (p.size() % 3 != 0 || t.size() % 3 != 0)
            throw Error(SHG_ERR_BAD_SIZE, "positions and triangles must hold 3 numbers per vertex/face");
        shg_mesh* m = nullptr;
        check(shg_mesh_new(p.data(), p.size() / 3, t.data(), t.size() / 3, &m));
        return m;
    }
};

/// A triage report: counts, the outer shell's faces, the reason.
class Triage : public detail::Handle<shg_triage, shg_triage_free> {
public:
    explicit Triage(shg_triage* h) noexcept : Handle(h) {}
    /// Triage of `m` (`rules` NULL: the defaults).
    explicit Triage(const Mesh& m, const shg_triage_rules* rules = nullptr) : Handle(make(m, rules)) {}
    shg_triage_counts counts() const {
        shg_triage_counts c{};
        check(shg_triage_counts_get(get(), &c));
        return c;
    }
    bool usable() const { return counts().usable == 1; }
    std::vector<std::uint32_t> shell_faces() const {
        std::vector<std::uint32_t> f(shg_triage_shell_len(get()));
        check(shg_triage_shell_copy_into(get(), f.data(), f.size()));
        return f;
    }
    std::string reason() const {
        shg_string* s = nullptr;
        check(shg_triage_reason(get(), &s));
        return detail::take(s);
    }
    /// The default rules, to change and pass back.
    static shg_triage_rules default_rules() {
        shg_triage_rules r{};
        check(shg_triage_rules_default(&r));
        return r;
    }

private:
    static shg_triage* make(const Mesh& m, const shg_triage_rules* rules) {
        shg_triage* t = nullptr;
        check(shg_mesh_triage(m.get(), rules, &t));
        return t;
    }
};

/// Real SH coefficients (index i = l^2 + l + m) with their conventions.
class Coeffs : public detail::Handle<shg_coeffs, shg_coeffs_free> {
public:
    /// Takes ownership of a C handle.
    explicit Coeffs(shg_coeffs* h) noexcept : Handle(h) {}
    /// A set from (lmax+1)^2 values in frame SHG_FRAME_PRINCIPAL or SHG_FRAME_INPUT.
    Coeffs(const std::vector<double>& values, std::uint32_t frame) : Handle(make(values, frame)) {}

    Coeffs clone() const {
        shg_coeffs* c = nullptr;
        check(shg_coeffs_clone(get(), &c));
        return Coeffs(c);
    }
    std::size_t lmax() const noexcept { return shg_coeffs_lmax(get()); }
    std::size_t size() const noexcept { return shg_coeffs_len(get()); }
    std::uint32_t frame() const noexcept { return shg_coeffs_frame(get()); }
    std::vector<double> values() const {
        std::vector<double> v(size());
        check(shg_coeffs_copy_into(get(), v.data(), v.size()));
        return v;
    }
    /// The conventions as JSON.
    std::string conventions_json() const {
        shg_string* s = nullptr;
        check(shg_coeffs_conventions_json(get(), &s));
        return detail::take(s);
    }
    /// The Lanczos-filtered set from degree l0.
    Coeffs lanczos(std::size_t l0) const {
        shg_coeffs* c = nullptr;
        check(shg_coeffs_lanczos(get(), l0, &c));
        return Coeffs(c);
    }
    /// E(l), l = 0..lmax.
    std::vector<double> energy_spectrum() const {
        std::vector<double> e(lmax() + 1);
        check(shg_coeffs_energy_spectrum(get(), e.data(), e.size()));
        return e;
    }
    /// The set as .anm text.
    std::string to_anm() const {
        shg_string* s = nullptr;
        check(shg_coeffs_format_anm(get(), &s));
        return detail::take(s);
    }
    /// Parses .anm text.
    static Coeffs from_anm(const std::string& text) {
        shg_coeffs* c = nullptr;
        check(shg_coeffs_parse_anm(text.data(), text.size(), &c));
        return Coeffs(c);
    }
    /// Reads an .anm file.
    static Coeffs read_anm(const std::string& path) {
        shg_coeffs* c = nullptr;
        check(shg_coeffs_read_anm(path.c_str(), &c));
        return Coeffs(c);
    }
    /// Writes an .anm file (atomically).
    void write_anm(const std::string& path) const { check(shg_coeffs_write_anm(get(), path.c_str())); }
    /// Shape descriptors of the SH surface (grid oversampling >= 1; the default is the library's,
    /// that of `shgrain describe`: shg_describe_oversampling_default()).
    shg_descriptors descriptors(double oversampling = shg_describe_oversampling_default()) const {
        shg_descriptors d{};
        check(shg_coeffs_descriptors(get(), oversampling, &d));
        return d;
    }
    /// The surface as a closed mesh with 20 resolution^2 triangles.
    Mesh reconstruct(std::size_t resolution) const {
        shg_mesh* m = nullptr;
        check(shg_coeffs_reconstruct(get(), resolution, &m));
        return Mesh(m);
    }
    /// r(theta, phi) at each direction.
    std::vector<double> eval(const std::vector<double>& theta, const std::vector<double>& phi) const {
        if (theta.size() != phi.size()) throw Error(SHG_ERR_BAD_SIZE, "theta and phi differ in length");
        std::vector<double> r(theta.size());
        check(shg_coeffs_eval(get(), theta.data(), phi.data(), theta.size(), r.data()));
        return r;
    }

private:
    static shg_coeffs* make(const std::vector<double>& v, std::uint32_t frame) {
        shg_coeffs* c = nullptr;
        check(shg_coeffs_new(v.data(), v.size(), frame, &c));
        return c;
    }
};

/// Fit options (defaults: lmax 20, Gauss-Legendre oversampling 2, no Lanczos filter).
class FitOptions : public detail::Handle<shg_fit_options, shg_fit_options_free> {
public:
    FitOptions() : Handle(make()) {}
    FitOptions& lmax(std::size_t l) { check(shg_fit_options_set_lmax(get(), l)); return *this; }
    FitOptions& lanczos(std::size_t l0) { check(shg_fit_options_set_lanczos(get(), l0)); return *this; }
    FitOptions& no_lanczos() { check(shg_fit_options_clear_lanczos(get())); return *this; }
    FitOptions& gauss_legendre(double oversampling) {
        check(shg_fit_options_set_gauss_legendre(get(), oversampling));
        return *this;
    }
    FitOptions& elements(std::uint32_t layout, std::size_t n_elements, std::size_t ng) {
        check(shg_fit_options_set_elements(get(), layout, n_elements, ng));
        return *this;
    }

private:
    static shg_fit_options* make() {
        shg_fit_options* o = nullptr;
        check(shg_fit_options_new(&o));
        return o;
    }
};

/// A fitted grain.
class Fit : public detail::Handle<shg_fit, shg_fit_free> {
public:
    explicit Fit(shg_fit* h) noexcept : Handle(h) {}
    /// Coefficients in the principal frame.
    Coeffs coeffs() const {
        shg_coeffs* c = nullptr;
        check(shg_fit_coeffs(get(), &c));
        return Coeffs(c);
    }
    shg_frame frame() const {
        shg_frame f{};
        check(shg_fit_frame(get(), &f));
        return f;
    }
    double multi_fraction() const noexcept { return shg_fit_multi_fraction(get()); }
    double miss_fraction() const noexcept { return shg_fit_miss_fraction(get()); }
    std::size_t ray_count() const noexcept { return shg_fit_ray_count(get()); }
};

/// A reusable fitter (the quadrature plan is built once); `fit` may run on several threads.
class Fitter : public detail::Handle<shg_fitter, shg_fitter_free> {
public:
    explicit Fitter(const FitOptions& o) : Handle(make(o)) {}
    Fit fit(const Mesh& m) const {
        shg_fit* f = nullptr;
        check(shg_fitter_fit(get(), m.get(), &f));
        return Fit(f);
    }
    std::size_t ray_count() const noexcept { return shg_fitter_ray_count(get()); }

private:
    static shg_fitter* make(const FitOptions& o) {
        shg_fitter* f = nullptr;
        check(shg_fitter_new(o.get(), &f));
        return f;
    }
};

/// Fits one mesh.
inline Fit fit(const Mesh& m, const FitOptions& o = FitOptions()) {
    shg_fit* f = nullptr;
    check(shg_fit_mesh(m.get(), o.get(), &f));
    return Fit(f);
}

/// A population: named coefficient sets of one set of conventions (a coefficient table).
class Population : public detail::Handle<shg_population, shg_population_free> {
public:
    /// Takes ownership of a C handle.
    explicit Population(shg_population* h) noexcept : Handle(h) {}
    /// An empty population; the first grain pushed sets its conventions.
    Population() : Handle(make()) {}
    /// Reads a coefficient CSV (with its .json sidecar) or one .anm file.
    static Population read(const std::string& path) {
        shg_population* p = nullptr;
        check(shg_population_read(path.c_str(), &p));
        return Population(p);
    }
    /// Writes the coefficient CSV and its .json sidecar (atomically).
    void write(const std::string& path) const { check(shg_population_write(get(), path.c_str())); }
    /// Appends a copy of `c` named `name` (no comma, quote or line break).
    void push(const std::string& name, const Coeffs& c) {
        check(shg_population_push(get(), name.c_str(), c.get()));
    }
    std::size_t size() const noexcept { return shg_population_len(get()); }
    /// Grain `i`'s coefficients (a new handle).
    Coeffs coeffs(std::size_t i) const {
        shg_coeffs* c = nullptr;
        check(shg_population_get(get(), i, &c));
        return Coeffs(c);
    }
    /// Grain `i`'s name.
    std::string name(std::size_t i) const {
        shg_string* s = nullptr;
        check(shg_population_name(get(), i, &s));
        return detail::take(s);
    }

private:
    static shg_population* make() {
        shg_population* p = nullptr;
        check(shg_population_new(&p));
        return p;
    }
};

/// Model-fit options (defaults as `shgrain model fit`: KDE, 99% of the variance, no clusters,
/// size independent of shape, 4 folds, seed 0).
class ModelOptions : public detail::Handle<shg_model_options, shg_model_options_free> {
public:
    ModelOptions() : Handle(make()) {}
    /// SHG_MODEL_GAUSSIAN, _NATAF, _KDE or _MKDE.
    ModelOptions& kind(std::uint32_t k) { check(shg_model_options_set_kind(get(), k)); return *this; }
    ModelOptions& variance(double fraction) { check(shg_model_options_set_variance(get(), fraction)); return *this; }
    ModelOptions& components(std::size_t m) { check(shg_model_options_set_components(get(), m)); return *this; }
    /// A Gaussian mixture of n clusters (0: none).
    ModelOptions& clusters(std::size_t n) { check(shg_model_options_set_clusters(get(), n)); return *this; }
    ModelOptions& clusters_auto() { check(shg_model_options_set_clusters_auto(get())); return *this; }
    ModelOptions& size_joint(bool joint) { check(shg_model_options_set_size_joint(get(), joint ? 1 : 0)); return *this; }
    ModelOptions& folds(std::size_t n) { check(shg_model_options_set_folds(get(), n)); return *this; }
    ModelOptions& seed(std::uint64_t s) { check(shg_model_options_set_seed(get(), s)); return *this; }

private:
    static shg_model_options* make() {
        shg_model_options* o = nullptr;
        check(shg_model_options_new(&o));
        return o;
    }
};

/// A generative model of a population (read-only once made; may be sampled from threads).
class Model : public detail::Handle<shg_model, shg_model_free> {
public:
    /// Takes ownership of a C handle.
    explicit Model(shg_model* h) noexcept : Handle(h) {}
    /// Fits a model to `p` (as `shgrain model fit`).
    Model(const Population& p, const ModelOptions& o = ModelOptions()) : Handle(make(p, o)) {}
    /// Reads a model file (`shgrain model fit` or `write`).
    static Model read(const std::string& path) {
        shg_model* m = nullptr;
        check(shg_model_read(path.c_str(), &m));
        return Model(m);
    }
    /// Parses a model file's JSON text.
    static Model parse(const std::string& text) {
        shg_model* m = nullptr;
        check(shg_model_parse(text.data(), text.size(), &m));
        return Model(m);
    }
    /// Writes the model file (atomically).
    void write(const std::string& path) const { check(shg_model_write(get(), path.c_str())); }
    /// The model file's JSON text.
    std::string to_json() const {
        shg_string* s = nullptr;
        check(shg_model_to_json(get(), &s));
        return detail::take(s);
    }
    std::size_t lmax() const noexcept { return shg_model_lmax(get()); }
    std::size_t component_count() const noexcept { return shg_model_component_count(get()); }
    /// `n` virtual grains drawn with `seed`, named virtual_<i> (as `shgrain sample`).
    Population sample(std::size_t n, std::uint64_t seed) const {
        shg_population* p = nullptr;
        check(shg_model_sample(get(), n, seed, &p));
        return Population(p);
    }

private:
    static shg_model* make(const Population& p, const ModelOptions& o) {
        shg_model* m = nullptr;
        check(shg_model_fit(p.get(), o.get(), &m));
        return m;
    }
};

/// Clump options (defaults as `shgrain clump`: coverage, 20 spheres, 48 voxels, free radii).
class ClumpOptions : public detail::Handle<shg_clump_options, shg_clump_options_free> {
public:
    ClumpOptions() : Handle(make()) {}
    /// SHG_CLUMP_EDT or SHG_CLUMP_COVERAGE.
    ClumpOptions& method(std::uint32_t m) { check(shg_clump_options_set_method(get(), m)); return *this; }
    ClumpOptions& spheres(std::size_t n) { check(shg_clump_options_set_spheres(get(), n)); return *this; }
    ClumpOptions& max_volume_error(double e) { check(shg_clump_options_set_max_volume_error(get(), e)); return *this; }
    ClumpOptions& max_surface_error(double e) { check(shg_clump_options_set_max_surface_error(get(), e)); return *this; }
    ClumpOptions& min_radius(double r) { check(shg_clump_options_set_min_radius(get(), r)); return *this; }
    ClumpOptions& equal_radius(bool equal) { check(shg_clump_options_set_equal_radius(get(), equal ? 1 : 0)); return *this; }
    ClumpOptions& voxels(std::size_t n) { check(shg_clump_options_set_voxels(get(), n)); return *this; }
    ClumpOptions& max_spheres(std::size_t n) { check(shg_clump_options_set_max_spheres(get(), n)); return *this; }

private:
    static shg_clump_options* make() {
        shg_clump_options* o = nullptr;
        check(shg_clump_options_new(&o));
        return o;
    }
};

/// Quality of a clump against its grain (the columns of `quality.csv`).
using ClumpQuality = shg_clump_quality;

/// A sphere clump of a closed grain mesh (as `shgrain clump` on its outer shell).
class Clump : public detail::Handle<shg_clump, shg_clump_free> {
public:
    /// Takes ownership of a C handle.
    explicit Clump(shg_clump* h) noexcept : Handle(h) {}
    /// The clump of `m` (closed, outward: pass `outer_shell()` of a raw scan).
    Clump(const Mesh& m, const ClumpOptions& o = ClumpOptions()) : Handle(make(m, o)) {}
    std::size_t sphere_count() const noexcept { return shg_clump_sphere_count(get()); }
    /// The spheres as x y z r: in the principal frame with the clump's centre of mass at the
    /// origin (the clump file's convention), or in the input mesh's coordinates.
    std::vector<double> spheres(bool input_frame = false) const {
        std::vector<double> s(4 * sphere_count());
        check(shg_clump_copy_spheres(get(), input_frame ? 1 : 0, s.data(), s.size()));
        return s;
    }
    ClumpQuality quality() const {
        ClumpQuality q{};
        check(shg_clump_get_quality(get(), &q));
        return q;
    }
    /// Writes the clump file (x y z r per line, atomically), the frame chosen as in `spheres`.
    void write(const std::string& path, bool input_frame = false) const {
        check(shg_clump_write(get(), input_frame ? 1 : 0, path.c_str()));
    }

private:
    static shg_clump* make(const Mesh& m, const ClumpOptions& o) {
        shg_clump* c = nullptr;
        check(shg_mesh_clump(m.get(), o.get(), &c));
        return c;
    }
};

}  // namespace shg

#endif  // SHGRAIN_HPP
