/*
 * C test of the shgrain ABI: every exported function, with its error paths (NULL
 * arguments, bad sizes, malformed meshes), run under valgrind by tests/ffi/mod.rs.
 * Prints "N passed, M failed" and exits non-zero on any failure.
 */
#include "shgrain.h"

#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static int passed = 0, failed = 0;

#define CHECK(cond, ...)                                                        \
    do {                                                                        \
        if (cond) {                                                             \
            passed++;                                                           \
        } else {                                                                \
            failed++;                                                           \
            fprintf(stderr, "FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond);     \
            fprintf(stderr, __VA_ARGS__);                                       \
            fprintf(stderr, "\n");                                              \
        }                                                                       \
    } while (0)

/* The status must be `want`; on failure print the library's message. */
#define EXPECT(call, want)                                                      \
    do {                                                                        \
        shg_status st_ = (call);                                                \
        char msg_[512];                                                         \
        shg_last_error(msg_, sizeof msg_);                                      \
        CHECK(st_ == (want), "%s gave %s (%s), wanted %s", #call,              \
              shg_status_name(st_), msg_, shg_status_name(want));              \
    } while (0)

static double rel(double a, double b) { return fabs(a - b) / fabs(b); }

static int last_error_contains(const char *needle) {
    char buf[512];
    shg_last_error(buf, sizeof buf);
    return strstr(buf, needle) != NULL;
}

/* A unit cube, outward: 8 vertices, 12 triangles. */
static const double CUBE_P[24] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0,
                                  0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1};
static const uint32_t CUBE_T[36] = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                                    1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7};

static void test_version(void) {
    char want[64];
    sprintf(want, "%d.%d.%d", SHG_VERSION_MAJOR, SHG_VERSION_MINOR, SHG_VERSION_PATCH);
    CHECK(strcmp(shg_version(), want) == 0, "runtime %s, macros %s", shg_version(), want);
    CHECK(shg_abi_version() == SHG_ABI_VERSION, "abi %u vs %u", shg_abi_version(), SHG_ABI_VERSION);
    CHECK(strcmp(shg_status_name(SHG_ERR_MESH), "SHG_ERR_MESH") == 0, "%s", shg_status_name(SHG_ERR_MESH));
    CHECK(strcmp(shg_status_name(9999), "SHG_UNKNOWN_STATUS") == 0, "%s", shg_status_name(9999));
}

static void test_last_error_and_panic(void) {
    char small[8], big[256];
    size_t need;
    EXPECT(shg_debug_panic(), SHG_ERR_PANIC);
    need = shg_last_error(NULL, 0);
    CHECK(need > 8, "need %zu", need);
    CHECK(shg_last_error(small, sizeof small) == need, "same need");
    CHECK(small[7] == '\0' && strlen(small) == 7, "truncated to %zu", strlen(small));
    CHECK(shg_last_error(big, sizeof big) == need && strlen(big) + 1 == need, "full copy");
    CHECK(strstr(big, "panic") != NULL, "%s", big);
    /* a success clears the message */
    CHECK(shg_abi_version() == SHG_ABI_VERSION, "abi");
    {
        shg_mesh *m = NULL;
        EXPECT(shg_mesh_new_geodesic_sphere(1, &m), SHG_OK);
        CHECK(shg_last_error(big, sizeof big) == 1 && big[0] == '\0', "cleared: %s", big);
        shg_mesh_free(m);
    }
}

static void test_mesh(void) {
    shg_mesh *m = NULL, *c = NULL, *sentinel = (shg_mesh *)&passed;
    shg_measures mm;
    double pos[24];
    uint32_t tri[36];
    size_t i;
    const double nan_p[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    double bad_p[9];
    const uint32_t bad_t[3] = {0, 1, 8};

    EXPECT(shg_mesh_new(CUBE_P, 8, CUBE_T, 12, &m), SHG_OK);
    CHECK(shg_mesh_vertex_count(m) == 8 && shg_mesh_face_count(m) == 12, "counts");
    CHECK(shg_mesh_vertex_count(NULL) == 0 && shg_mesh_face_count(NULL) == 0, "NULL counts");

    EXPECT(shg_mesh_measures(m, &mm), SHG_OK);
    CHECK(rel(mm.area, 6.0) < 1e-15, "area %.17g", mm.area);
    CHECK(rel(mm.volume, 1.0) < 1e-15, "volume %.17g", mm.volume);
    for (i = 0; i < 3; i++) CHECK(fabs(mm.centroid[i] - 0.5) < 1e-15, "centroid %g", mm.centroid[i]);
    CHECK(rel(mm.inertia[0], 1.0 / 6.0) < 1e-14 && fabs(mm.inertia[1]) < 1e-15, "inertia %.17g %.17g",
          mm.inertia[0], mm.inertia[1]);
    CHECK(rel(mm.second_moment[4], 1.0 / 12.0) < 1e-14, "second moment %.17g", mm.second_moment[4]);
    EXPECT(shg_mesh_measures(NULL, &mm), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_mesh_measures(m, NULL), SHG_ERR_NULL_ARGUMENT);
    CHECK(last_error_contains("out_measures"), "names the argument");

    /* copies: exact size, too small (nothing written), NULL */
    memset(pos, 0, sizeof pos);
    EXPECT(shg_mesh_copy_positions(m, pos, 24), SHG_OK);
    CHECK(memcmp(pos, CUBE_P, sizeof pos) == 0, "positions round trip");
    EXPECT(shg_mesh_copy_triangles(m, tri, 36), SHG_OK);
    CHECK(memcmp(tri, CUBE_T, sizeof tri) == 0, "triangles round trip");
    pos[0] = -7.0;
    EXPECT(shg_mesh_copy_positions(m, pos, 23), SHG_ERR_BAD_SIZE);
    CHECK(pos[0] == -7.0, "nothing written on failure");
    EXPECT(shg_mesh_copy_triangles(m, tri, 35), SHG_ERR_BAD_SIZE);
    EXPECT(shg_mesh_copy_positions(m, NULL, 24), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_mesh_copy_triangles(NULL, tri, 36), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_mesh_copy_triangles(m, NULL, 36), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_mesh_copy_positions(NULL, pos, 24), SHG_ERR_NULL_ARGUMENT);

    /* malformed meshes: out is left untouched */
    c = sentinel;
    EXPECT(shg_mesh_new(CUBE_P, 8, bad_t, 1, &c), SHG_ERR_MESH);
    CHECK(c == sentinel, "out untouched");
    CHECK(last_error_contains("triangle 0"), "names the triangle");
    memcpy(bad_p, nan_p, sizeof bad_p);
    bad_p[4] = NAN;
    EXPECT(shg_mesh_new(bad_p, 3, CUBE_T, 1, &c), SHG_ERR_MESH);
    CHECK(last_error_contains("vertex 1"), "names the vertex");
    EXPECT(shg_mesh_new(CUBE_P, 8, CUBE_T, 0, &c), SHG_ERR_MESH); /* no triangle */
    EXPECT(shg_mesh_new(NULL, 8, CUBE_T, 12, &c), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_mesh_new(CUBE_P, 8, NULL, 12, &c), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_mesh_new(CUBE_P, 8, CUBE_T, 12, NULL), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_mesh_new(CUBE_P, (size_t)-1, CUBE_T, 12, &c), SHG_ERR_BAD_SIZE);
    CHECK(c == sentinel, "out untouched");

    /* clone, transform (a reflection keeps the mesh outward) */
    EXPECT(shg_mesh_clone(m, &c), SHG_OK);
    {
        const double refl[9] = {-1, 0, 0, 0, 1, 0, 0, 0, 1}, t[3] = {1, 2, 3}, bad[3] = {0, INFINITY, 0};
        EXPECT(shg_mesh_transform(c, refl, t), SHG_OK);
        EXPECT(shg_mesh_measures(c, &mm), SHG_OK);
        CHECK(rel(mm.volume, 1.0) < 1e-15, "volume after reflection %.17g", mm.volume);
        CHECK(fabs(mm.centroid[0] - 0.5) < 1e-15 && fabs(mm.centroid[2] - 3.5) < 1e-15, "moved centroid");
        EXPECT(shg_mesh_transform(c, refl, bad), SHG_ERR_PARAM);
        EXPECT(shg_mesh_transform(NULL, refl, t), SHG_ERR_NULL_ARGUMENT);
        EXPECT(shg_mesh_transform(c, NULL, t), SHG_ERR_NULL_ARGUMENT);
        EXPECT(shg_mesh_transform(c, refl, NULL), SHG_ERR_NULL_ARGUMENT);
    }
    EXPECT(shg_mesh_clone(NULL, &c), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_mesh_clone(m, NULL), SHG_ERR_NULL_ARGUMENT);
    shg_mesh_free(c);
    shg_mesh_free(m);
    shg_mesh_free(NULL);

    /* geodesic sphere: 20 n^2 faces, 10 n^2 + 2 vertices, area -> 4 pi */
    EXPECT(shg_mesh_new_geodesic_sphere(8, &m), SHG_OK);
    CHECK(shg_mesh_face_count(m) == 1280 && shg_mesh_vertex_count(m) == 642, "sphere counts");
    EXPECT(shg_mesh_measures(m, &mm), SHG_OK);
    CHECK(mm.area < 4 * M_PI && rel(mm.area, 4 * M_PI) < 0.01, "sphere area %g", mm.area);
    shg_mesh_free(m);
    m = sentinel;
    EXPECT(shg_mesh_new_geodesic_sphere(0, &m), SHG_ERR_PARAM);
    EXPECT(shg_mesh_new_geodesic_sphere(5000, &m), SHG_ERR_PARAM);
    CHECK(m == sentinel, "out untouched");
    EXPECT(shg_mesh_new_geodesic_sphere(1, NULL), SHG_ERR_NULL_ARGUMENT);
}

static void test_coeffs(void) {
    /* a sphere of radius 2: c0 = sqrt(4 pi) * 2 */
    double v[9] = {0}, out[9], e[3], theta[2] = {0.3, 2.0}, phi[2] = {0.1, 2.5}, r[2];
    shg_coeffs *c = NULL, *f = NULL, *sentinel = (shg_coeffs *)&passed;
    shg_string *js = NULL;
    char buf[1024];
    size_t n;
    v[0] = sqrt(4 * M_PI) * 2.0;
    v[2] = 0.5; /* l = 1, m = 0 */
    EXPECT(shg_coeffs_new(v, 9, SHG_FRAME_INPUT, &c), SHG_OK);
    CHECK(shg_coeffs_len(c) == 9 && shg_coeffs_lmax(c) == 2, "len %zu lmax %zu", shg_coeffs_len(c),
          shg_coeffs_lmax(c));
    CHECK(shg_coeffs_frame(c) == SHG_FRAME_INPUT, "frame");
    CHECK(shg_coeffs_len(NULL) == 0 && shg_coeffs_lmax(NULL) == 0 && shg_coeffs_frame(NULL) == UINT32_MAX,
          "NULL getters");
    EXPECT(shg_coeffs_copy_into(c, out, 9), SHG_OK);
    CHECK(memcmp(out, v, sizeof v) == 0, "values round trip");
    EXPECT(shg_coeffs_copy_into(c, out, 8), SHG_ERR_BAD_SIZE);
    EXPECT(shg_coeffs_copy_into(NULL, out, 9), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_coeffs_copy_into(c, NULL, 9), SHG_ERR_NULL_ARGUMENT);

    /* r = 2 + 0.5 Y10 = 2 + 0.5 sqrt(3/(4 pi)) cos(phi) */
    EXPECT(shg_coeffs_eval(c, theta, phi, 2, r), SHG_OK);
    for (n = 0; n < 2; n++) {
        double want = 2.0 + 0.5 * sqrt(3.0 / (4 * M_PI)) * cos(phi[n]);
        CHECK(fabs(r[n] - want) < 1e-14, "r %.17g want %.17g", r[n], want);
    }
    theta[1] = NAN;
    EXPECT(shg_coeffs_eval(c, theta, phi, 2, r), SHG_ERR_PARAM);
    EXPECT(shg_coeffs_eval(c, NULL, phi, 2, r), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_coeffs_eval(c, theta, NULL, 2, r), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_coeffs_eval(NULL, theta, phi, 2, r), SHG_ERR_NULL_ARGUMENT);
    theta[1] = 2.0;
    EXPECT(shg_coeffs_eval(c, theta, phi, 2, NULL), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_coeffs_eval(c, theta, phi, 0, NULL), SHG_OK);

    EXPECT(shg_coeffs_energy_spectrum(c, e, 3), SHG_OK);
    CHECK(fabs(e[0] - v[0]) < 1e-15 && fabs(e[1] - 0.5) < 1e-15 && e[2] == 0.0, "energy %g %g %g", e[0], e[1], e[2]);
    EXPECT(shg_coeffs_energy_spectrum(c, e, 2), SHG_ERR_BAD_SIZE);
    EXPECT(shg_coeffs_energy_spectrum(NULL, e, 3), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_coeffs_energy_spectrum(c, NULL, 3), SHG_ERR_NULL_ARGUMENT);

    /* principal frame: the off-centre near-sphere comes back centred (its l = 1 terms shrink) */
    {
        shg_coeffs *pf = NULL;
        double pv[9];
        uint64_t mb = 0;
        double mw = 0;
        EXPECT(shg_coeffs_to_principal_frame(c, &pf, NULL), SHG_OK);
        EXPECT(shg_coeffs_copy_into(pf, pv, 9), SHG_OK);
        CHECK(fabs(pv[1]) < 0.05 && fabs(pv[2]) < 0.05 && fabs(pv[3]) < 0.05, "recentred: %g %g %g", pv[1], pv[2], pv[3]);
        CHECK(shg_coeffs_frame(pf) == SHG_FRAME_PRINCIPAL, "principal frame");
        shg_coeffs_free(pf);
        EXPECT(shg_coeffs_to_principal_frame(NULL, &pf, NULL), SHG_ERR_NULL_ARGUMENT);
        EXPECT(shg_coeffs_to_principal_frame(c, NULL, NULL), SHG_ERR_NULL_ARGUMENT);
        /* resource limits: read, set back, NULL refused */
        EXPECT(shg_resource_limits(&mb, &mw), SHG_OK);
        CHECK(mb > 0 && mw > 0, "limits %llu %g", (unsigned long long)mb, mw);
        EXPECT(shg_set_resource_limits(mb, mw), SHG_OK);
        EXPECT(shg_resource_limits(NULL, &mw), SHG_ERR_NULL_ARGUMENT);
    }

    /* Lanczos: factor 1 below l0, sinc((l - l0) pi / (lmax - l0)), 0 at lmax */
    EXPECT(shg_coeffs_lanczos(c, 1, &f), SHG_OK);
    EXPECT(shg_coeffs_copy_into(f, out, 9), SHG_OK);
    CHECK(out[0] == v[0] && out[2] == v[2], "factor 1 at l=0 and l=l0");
    shg_coeffs_free(f);
    f = sentinel;
    EXPECT(shg_coeffs_lanczos(c, 3, &f), SHG_ERR_PARAM);
    EXPECT(shg_coeffs_lanczos(NULL, 1, &f), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_coeffs_lanczos(c, 1, NULL), SHG_ERR_NULL_ARGUMENT);
    CHECK(f == sentinel, "out untouched");
    EXPECT(shg_coeffs_lanczos(c, 0, &f), SHG_OK);
    {
        shg_coeffs *g = sentinel;
        EXPECT(shg_coeffs_lanczos(f, 0, &g), SHG_ERR_MISMATCH); /* already filtered */
        CHECK(g == sentinel, "out untouched");
    }

    /* conventions travel with the set */
    EXPECT(shg_coeffs_conventions_json(f, &js), SHG_OK);
    n = shg_string_len(js);
    CHECK(n > 20, "json length %zu", n);
    EXPECT(shg_string_copy_into(js, buf, n), SHG_ERR_BAD_SIZE); /* no room for the NUL */
    EXPECT(shg_string_copy_into(js, buf, sizeof buf), SHG_OK);
    CHECK(strlen(buf) == n, "copied length");
    CHECK(strstr(buf, "lanczos") != NULL && strstr(buf, "\"input\"") != NULL && strstr(buf, "\"lmax\":2") != NULL,
          "%s", buf);
    EXPECT(shg_string_copy_into(NULL, buf, sizeof buf), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_string_copy_into(js, NULL, sizeof buf), SHG_ERR_NULL_ARGUMENT);
    CHECK(shg_string_len(NULL) == 0, "NULL len");
    shg_string_free(js);
    shg_string_free(NULL);
    EXPECT(shg_coeffs_conventions_json(NULL, &js), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_coeffs_conventions_json(c, NULL), SHG_ERR_NULL_ARGUMENT);

    {
        shg_coeffs *k = NULL;
        EXPECT(shg_coeffs_clone(c, &k), SHG_OK);
        CHECK(shg_coeffs_len(k) == 9, "clone");
        shg_coeffs_free(k);
        EXPECT(shg_coeffs_clone(NULL, &k), SHG_ERR_NULL_ARGUMENT);
        EXPECT(shg_coeffs_clone(c, NULL), SHG_ERR_NULL_ARGUMENT);
    }
    shg_coeffs_free(f);
    shg_coeffs_free(c);
    shg_coeffs_free(NULL);

    /* bad inputs */
    c = sentinel;
    EXPECT(shg_coeffs_new(v, 8, SHG_FRAME_INPUT, &c), SHG_ERR_BAD_SIZE); /* not a square */
    EXPECT(shg_coeffs_new(v, 0, SHG_FRAME_INPUT, &c), SHG_ERR_BAD_SIZE);
    EXPECT(shg_coeffs_new(v, 9, 7, &c), SHG_ERR_PARAM);
    EXPECT(shg_coeffs_new(NULL, 9, SHG_FRAME_INPUT, &c), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_coeffs_new(v, 9, SHG_FRAME_INPUT, NULL), SHG_ERR_NULL_ARGUMENT);
    v[3] = NAN;
    EXPECT(shg_coeffs_new(v, 9, SHG_FRAME_PRINCIPAL, &c), SHG_ERR_NUMERIC);
    CHECK(last_error_contains("c3"), "names the coefficient");
    CHECK(c == sentinel, "out untouched");
}


static const char *tmpdir = ".";

/* A polyhedral ellipsoid: the geodesic sphere (n = 12) scaled by (1, 1.5, 2) and moved. */
static shg_mesh *ellipsoid_mesh(void) {
    shg_mesh *m = NULL;
    const double s[9] = {1, 0, 0, 0, 1.5, 0, 0, 0, 2}, t[3] = {3, -1, 0.5};
    if (shg_mesh_new_geodesic_sphere(12, &m) != SHG_OK || shg_mesh_transform(m, s, t) != SHG_OK) abort();
    return m;
}

static void test_frame(void) {
    shg_mesh *m = ellipsoid_mesh(), *local = NULL, *sentinel = (shg_mesh *)&passed;
    shg_frame f, g;
    shg_measures mm, ml;
    double cube_flipped_t[36];
    uint32_t ft[36];
    size_t i;
    (void)cube_flipped_t;
    EXPECT(shg_mesh_principal_frame(m, &f), SHG_OK);
    EXPECT(shg_mesh_measures(m, &mm), SHG_OK);
    CHECK(rel(f.volume, mm.volume) < 1e-12, "frame volume %.17g vs %.17g", f.volume, mm.volume);
    for (i = 0; i < 3; i++) CHECK(fabs(f.centroid[i] - mm.centroid[i]) < 1e-12, "centroid %zu", i);
    /* a <= b <= c close to 1, 1.5, 2 (polyhedral: slightly smaller); x carries the largest inertia */
    CHECK(f.semi_axes[0] <= f.semi_axes[1] && f.semi_axes[1] <= f.semi_axes[2], "ordered semi-axes");
    CHECK(rel(f.semi_axes[0], 1.0) < 0.01 && rel(f.semi_axes[1], 1.5) < 0.01 && rel(f.semi_axes[2], 2.0) < 0.01,
          "semi-axes %g %g %g", f.semi_axes[0], f.semi_axes[1], f.semi_axes[2]);
    CHECK(f.moments[0] >= f.moments[1] && f.moments[1] >= f.moments[2], "ordered moments");
    CHECK(fabs(fabs(f.rotation[0]) - 1) < 1e-9 && fabs(fabs(f.rotation[4]) - 1) < 1e-9 &&
          fabs(fabs(f.rotation[8]) - 1) < 1e-9, "axes along x, y, z");
    EXPECT(shg_mesh_to_frame(m, &f, &local), SHG_OK);
    EXPECT(shg_mesh_measures(local, &ml), SHG_OK);
    for (i = 0; i < 3; i++) CHECK(fabs(ml.centroid[i]) < 1e-12, "local centroid %g", ml.centroid[i]);
    CHECK(rel(ml.volume, mm.volume) < 1e-12, "rigid motion keeps the volume");
    shg_mesh_free(local);
    g = f;
    g.rotation[2] = NAN;
    local = sentinel;
    EXPECT(shg_mesh_to_frame(m, &g, &local), SHG_ERR_PARAM);
    EXPECT(shg_mesh_to_frame(NULL, &f, &local), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_mesh_to_frame(m, NULL, &local), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_mesh_to_frame(m, &f, NULL), SHG_ERR_NULL_ARGUMENT);
    CHECK(local == sentinel, "out untouched");
    EXPECT(shg_mesh_principal_frame(NULL, &f), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_mesh_principal_frame(m, NULL), SHG_ERR_NULL_ARGUMENT);
    shg_mesh_free(m);
    /* inside-out cube: no positive volume */
    for (i = 0; i < 12; i++) {
        ft[3 * i] = CUBE_T[3 * i];
        ft[3 * i + 1] = CUBE_T[3 * i + 2];
        ft[3 * i + 2] = CUBE_T[3 * i + 1];
    }
    EXPECT(shg_mesh_new(CUBE_P, 8, ft, 12, &m), SHG_OK);
    g = f;
    EXPECT(shg_mesh_principal_frame(m, &g), SHG_ERR_MESH);
    CHECK(memcmp(&g, &f, sizeof f) == 0, "frame untouched on failure");
    shg_mesh_free(m);
}

static shg_fitter *shared_fitter;
static shg_mesh *shared_mesh;

static void *fit_worker(void *arg) {
    double *c0 = arg, all[49];
    shg_fit *fit = NULL;
    shg_coeffs *c = NULL;
    *c0 = NAN;
    if (shg_fitter_fit(shared_fitter, shared_mesh, &fit) == SHG_OK && shg_fit_coeffs(fit, &c) == SHG_OK &&
        shg_coeffs_copy_into(c, all, 49) == SHG_OK)
        *c0 = all[0];
    shg_coeffs_free(c);
    shg_fit_free(fit);
    return NULL;
}

static void test_fit(void) {
    shg_fit_options *o = NULL;
    shg_fitter *ft = NULL;
    shg_fit *fit = NULL, *fsent = (shg_fit *)&passed;
    shg_coeffs *c = NULL;
    shg_mesh *m = ellipsoid_mesh(), *bad = NULL;
    shg_frame fr, mf;
    double v[49], e[7], e49[49], c0_gl, c0_el = 0, c0s[4];
    uint32_t open_t[33];
    size_t i;
    pthread_t th[4];

    EXPECT(shg_fit_options_new(&o), SHG_OK);
    EXPECT(shg_fit_options_set_lmax(o, 6), SHG_OK);
    EXPECT(shg_fit_mesh(m, o, &fit), SHG_OK);
    CHECK(shg_fit_ray_count(fit) > 49, "rays %zu", shg_fit_ray_count(fit));
    CHECK(shg_fit_miss_fraction(fit) == 0.0 && shg_fit_multi_fraction(fit) == 0.0, "star-shaped, closed");
    EXPECT(shg_fit_coeffs(fit, &c), SHG_OK);
    CHECK(shg_coeffs_lmax(c) == 6 && shg_coeffs_frame(c) == SHG_FRAME_PRINCIPAL, "lmax, frame");
    EXPECT(shg_coeffs_copy_into(c, v, 49), SHG_OK);
    c0_gl = v[0];
    /* mean radius of the ellipsoid (1, 1.5, 2) is about 1.46 */
    CHECK(v[0] / sqrt(4 * M_PI) > 1.3 && v[0] / sqrt(4 * M_PI) < 1.6, "c0 %g", v[0]);
    /* principal frame + symmetry: odd degrees vanish */
    EXPECT(shg_coeffs_energy_spectrum(c, e, 7), SHG_OK);
    CHECK(e[1] < 1e-3 * e[0] && e[3] < 1e-3 * e[0] && e[2] > 1e-2 * e[0], "spectrum %g %g %g %g", e[0], e[1], e[2], e[3]);
    EXPECT(shg_fit_frame(fit, &fr), SHG_OK);
    EXPECT(shg_mesh_principal_frame(m, &mf), SHG_OK);
    CHECK(memcmp(&fr, &mf, sizeof fr) == 0, "fit frame = principal frame");
    shg_coeffs_free(c);
    c = NULL;
    EXPECT(shg_fit_coeffs(NULL, &c), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_fit_coeffs(fit, NULL), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_fit_frame(NULL, &fr), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_fit_frame(fit, NULL), SHG_ERR_NULL_ARGUMENT);
    CHECK(isnan(shg_fit_multi_fraction(NULL)) && isnan(shg_fit_miss_fraction(NULL)) && shg_fit_ray_count(NULL) == 0,
          "NULL getters");
    shg_fit_free(fit);
    shg_fit_free(NULL);

    /* Lanczos from the options: recorded in the conventions */
    EXPECT(shg_fit_options_set_lanczos(o, 3), SHG_OK);
    EXPECT(shg_fit_mesh(m, o, &fit), SHG_OK);
    EXPECT(shg_fit_coeffs(fit, &c), SHG_OK);
    {
        shg_string *js = NULL;
        char buf[1024];
        EXPECT(shg_coeffs_conventions_json(c, &js), SHG_OK);
        EXPECT(shg_string_copy_into(js, buf, sizeof buf), SHG_OK);
        CHECK(strstr(buf, "\"l0\":3") != NULL && strstr(buf, "principal") != NULL, "%s", buf);
        shg_string_free(js);
    }
    EXPECT(shg_coeffs_copy_into(c, v, 49), SHG_OK);
    CHECK(fabs(v[0] - c0_gl) < 1e-15 * c0_gl, "degree 0 unfiltered");
    shg_coeffs_free(c);
    c = NULL;
    shg_fit_free(fit);
    EXPECT(shg_fit_options_clear_lanczos(o), SHG_OK);

    /* element quadrature agrees with Gauss-Legendre on c0 */
    EXPECT(shg_fit_options_set_elements(o, SHG_LAYOUT_SEMI_UNIFORM, 800, 3), SHG_OK);
    EXPECT(shg_fit_mesh(m, o, &fit), SHG_OK);
    EXPECT(shg_fit_coeffs(fit, &c), SHG_OK);
    EXPECT(shg_coeffs_copy_into(c, e49, 49), SHG_OK);
    c0_el = e49[0];
    shg_coeffs_free(c);
    c = NULL;
    shg_fit_free(fit);
    EXPECT(shg_fit_options_set_gauss_legendre(o, 3.0), SHG_OK);

    /* option errors; the lmax range is the one shg_fit_lmax_max reports */
    CHECK(shg_fit_lmax_max() == 200, "shg_fit_lmax_max() = %zu", shg_fit_lmax_max());
    EXPECT(shg_fit_options_set_lmax(o, shg_fit_lmax_max()), SHG_OK);
    EXPECT(shg_fit_options_set_lmax(o, shg_fit_lmax_max() + 1), SHG_ERR_PARAM);
    EXPECT(shg_fit_options_set_lmax(o, 201), SHG_ERR_PARAM);
    EXPECT(shg_fit_options_set_lmax(o, 6), SHG_OK);
    EXPECT(shg_fit_options_set_gauss_legendre(o, 0.5), SHG_ERR_PARAM);
    EXPECT(shg_fit_options_set_gauss_legendre(o, NAN), SHG_ERR_PARAM);
    EXPECT(shg_fit_options_set_elements(o, 9, 100, 2), SHG_ERR_PARAM);
    EXPECT(shg_fit_options_set_elements(o, SHG_LAYOUT_IGLOO, 0, 2), SHG_ERR_PARAM);
    EXPECT(shg_fit_options_set_lmax(NULL, 6), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_fit_options_set_lanczos(NULL, 3), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_fit_options_clear_lanczos(NULL), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_fit_options_set_gauss_legendre(NULL, 2), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_fit_options_set_elements(NULL, 0, 100, 2), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_fit_options_new(NULL), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_fit_options_set_lanczos(o, 7), SHG_OK); /* above lmax 6: refused when used */
    EXPECT(shg_fitter_new(o, &ft), SHG_ERR_PARAM);
    CHECK(ft == NULL, "out untouched");
    fit = fsent;
    EXPECT(shg_fit_mesh(m, o, &fit), SHG_ERR_PARAM);
    CHECK(fit == fsent, "out untouched");
    EXPECT(shg_fit_options_clear_lanczos(o), SHG_OK);

    /* a fitter shared by four threads gives the same bytes as one call */
    EXPECT(shg_fitter_new(o, &ft), SHG_OK);
    CHECK(shg_fitter_ray_count(ft) > 49 && shg_fitter_ray_count(NULL) == 0, "fitter rays");
    EXPECT(shg_fitter_fit(ft, m, &fit), SHG_OK);
    EXPECT(shg_fit_coeffs(fit, &c), SHG_OK);
    EXPECT(shg_coeffs_copy_into(c, v, 49), SHG_OK);
    shg_coeffs_free(c);
    c = NULL;
    shg_fit_free(fit);
    shared_fitter = ft;
    shared_mesh = m;
    for (i = 0; i < 4; i++) pthread_create(&th[i], NULL, fit_worker, &c0s[i]);
    for (i = 0; i < 4; i++) pthread_join(th[i], NULL);
    for (i = 0; i < 4; i++) CHECK(memcmp(&c0s[i], &v[0], sizeof v[0]) == 0, "thread %zu c0 %.17g vs %.17g", i, c0s[i], v[0]);
    fit = fsent;
    EXPECT(shg_fitter_fit(NULL, m, &fit), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_fitter_fit(ft, NULL, &fit), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_fitter_fit(ft, m, NULL), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_fitter_new(NULL, &ft), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_fitter_new(o, NULL), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_fit_mesh(NULL, o, &fit), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_fit_mesh(m, NULL, &fit), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_fit_mesh(m, o, NULL), SHG_ERR_NULL_ARGUMENT);

    /* malformed grains: an open cube (one face missing), an inside-out cube */
    for (i = 0; i < 33; i++) open_t[i] = CUBE_T[i];
    EXPECT(shg_mesh_new(CUBE_P, 8, open_t, 11, &bad), SHG_OK);
    EXPECT(shg_fitter_fit(ft, bad, &fit), SHG_ERR_MESH);
    CHECK(fit == fsent, "out untouched");
    shg_mesh_free(bad);
    {
        uint32_t flipped[36];
        for (i = 0; i < 12; i++) {
            flipped[3 * i] = CUBE_T[3 * i];
            flipped[3 * i + 1] = CUBE_T[3 * i + 2];
            flipped[3 * i + 2] = CUBE_T[3 * i + 1];
        }
        EXPECT(shg_mesh_new(CUBE_P, 8, flipped, 12, &bad), SHG_OK);
        EXPECT(shg_fitter_fit(ft, bad, &fit), SHG_ERR_MESH);
        shg_mesh_free(bad);
    }
    shg_fitter_free(ft);
    shg_fitter_free(NULL);
    shg_fit_options_free(o);
    shg_fit_options_free(NULL);
    shg_mesh_free(m);
    CHECK(fabs(c0_el - c0_gl) < 2e-3 * c0_gl, "element c0 %.10g vs GL %.10g", c0_el, c0_gl);
}

static void test_anm_and_reconstruct(void) {
    double v[9] = {0}, w[9];
    shg_coeffs *c = NULL, *d = NULL, *sentinel = (shg_coeffs *)&passed;
    shg_string *txt = NULL;
    shg_mesh *m = NULL, *msent = (shg_mesh *)&passed;
    shg_measures mm;
    char *buf, path[1024], badpath[1024];
    size_t n, i;
    const char *bad_anm = "0 0 3.5 0\n1 1 0.1 0.2\n1 0 oops 0\n";
    const char not_utf8[] = {'0', ' ', '0', ' ', (char)0xff, '\n'};

    v[0] = sqrt(4 * M_PI) * 2.0;
    v[1] = 0.1; v[2] = -0.2; v[3] = 0.3; v[6] = 0.05; v[8] = -0.07;
    EXPECT(shg_coeffs_new(v, 9, SHG_FRAME_INPUT, &c), SHG_OK);
    EXPECT(shg_coeffs_format_anm(c, &txt), SHG_OK);
    n = shg_string_len(txt);
    buf = malloc(n + 1);
    EXPECT(shg_string_copy_into(txt, buf, n + 1), SHG_OK);
    shg_string_free(txt);
    CHECK(strncmp(buf, "   0   0", 8) == 0, "first line %.30s", buf);
    EXPECT(shg_coeffs_parse_anm(buf, n, &d), SHG_OK);
    EXPECT(shg_coeffs_copy_into(d, w, 9), SHG_OK);
    for (i = 0; i < 9; i++) CHECK(fabs(w[i] - v[i]) < 1e-10, "anm round trip c%zu %.12g vs %.12g", i, w[i], v[i]);
    shg_coeffs_free(d);
    free(buf);

    sprintf(path, "%s/grain.anm", tmpdir);
    EXPECT(shg_coeffs_write_anm(c, path), SHG_OK);
    EXPECT(shg_coeffs_read_anm(path, &d), SHG_OK);
    EXPECT(shg_coeffs_copy_into(d, w, 9), SHG_OK);
    CHECK(fabs(w[3] - v[3]) < 1e-10, "file round trip");
    shg_coeffs_free(d);
    d = sentinel;
    sprintf(badpath, "%s/no/such/dir/grain.anm", tmpdir);
    EXPECT(shg_coeffs_write_anm(c, badpath), SHG_ERR_IO);
    EXPECT(shg_coeffs_read_anm(badpath, &d), SHG_ERR_IO);
    CHECK(last_error_contains("no/such/dir"), "names the path");
    EXPECT(shg_coeffs_parse_anm(bad_anm, strlen(bad_anm), &d), SHG_ERR_PARSE);
    CHECK(last_error_contains("<memory>:3"), "names the line");
    EXPECT(shg_coeffs_parse_anm(not_utf8, sizeof not_utf8, &d), SHG_ERR_PARSE);
    EXPECT(shg_coeffs_parse_anm("", 0, &d), SHG_ERR_PARSE);
    EXPECT(shg_coeffs_parse_anm(NULL, 5, &d), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_coeffs_parse_anm(bad_anm, 5, NULL), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_coeffs_read_anm(NULL, &d), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_coeffs_read_anm(path, NULL), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_coeffs_write_anm(NULL, path), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_coeffs_write_anm(c, NULL), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_coeffs_format_anm(NULL, &txt), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_coeffs_format_anm(c, NULL), SHG_ERR_NULL_ARGUMENT);
    CHECK(d == sentinel, "out untouched");
    shg_coeffs_free(c);

    /* reconstruction of a sphere of radius 2: every vertex at r = 2 */
    memset(v, 0, sizeof v);
    v[0] = sqrt(4 * M_PI) * 2.0;
    EXPECT(shg_coeffs_new(v, 9, SHG_FRAME_INPUT, &c), SHG_OK);
    EXPECT(shg_coeffs_reconstruct(c, 8, &m), SHG_OK);
    CHECK(shg_mesh_vertex_count(m) == 642 && shg_mesh_face_count(m) == 1280, "reconstruction counts");
    {
        double p[3 * 642];
        EXPECT(shg_mesh_copy_positions(m, p, 3 * 642), SHG_OK);
        for (i = 0; i < 642; i += 37)
            CHECK(fabs(sqrt(p[3 * i] * p[3 * i] + p[3 * i + 1] * p[3 * i + 1] + p[3 * i + 2] * p[3 * i + 2]) - 2) < 1e-14,
                  "vertex %zu on the sphere", i);
    }
    EXPECT(shg_mesh_measures(m, &mm), SHG_OK);
    CHECK(mm.volume > 0.98 * 4.0 / 3.0 * M_PI * 8 && mm.volume < 4.0 / 3.0 * M_PI * 8, "volume %g", mm.volume);
    shg_mesh_free(m);
    m = msent;
    EXPECT(shg_coeffs_reconstruct(c, 0, &m), SHG_ERR_PARAM);
    EXPECT(shg_coeffs_reconstruct(c, 1001, &m), SHG_ERR_PARAM);
    EXPECT(shg_coeffs_reconstruct(NULL, 4, &m), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_coeffs_reconstruct(c, 4, NULL), SHG_ERR_NULL_ARGUMENT);
    shg_coeffs_free(c);
    v[2] = 20.0; /* r = 2 + 20 Y10 < 0 near a pole: not a radial function */
    EXPECT(shg_coeffs_new(v, 9, SHG_FRAME_INPUT, &c), SHG_OK);
    EXPECT(shg_coeffs_reconstruct(c, 4, &m), SHG_ERR_NUMERIC);
    CHECK(m == msent, "out untouched");
    shg_coeffs_free(c);
}


static void test_io_and_triage(void) {
    shg_mesh *m = NULL, *r = NULL, *shell = NULL, *msent = (shg_mesh *)&passed, *two = NULL;
    shg_triage *t = NULL, *tsent = (shg_triage *)&passed;
    shg_triage_rules rules;
    shg_triage_counts tc;
    shg_string *why = NULL;
    char path[1024], bad[1024], buf[512];
    uint32_t faces[12], tri2[72];
    double pos2[48];
    size_t i;

    EXPECT(shg_mesh_new(CUBE_P, 8, CUBE_T, 12, &m), SHG_OK);
    sprintf(path, "%s/cube.stl", tmpdir);
    EXPECT(shg_mesh_write(m, path), SHG_OK);
    EXPECT(shg_mesh_read(path, &r), SHG_OK);
    CHECK(shg_mesh_vertex_count(r) == 8 && shg_mesh_face_count(r) == 12, "STL round trip welds to 8 vertices");
    shg_mesh_free(r);
    sprintf(path, "%s/cube.obj", tmpdir);
    EXPECT(shg_mesh_write(m, path), SHG_OK);
    EXPECT(shg_mesh_read(path, &r), SHG_OK);
    shg_mesh_free(r);
    r = msent;
    sprintf(bad, "%s/cube.xyz", tmpdir);
    EXPECT(shg_mesh_write(m, bad), SHG_ERR_PARAM);
    sprintf(bad, "%s/none/cube.stl", tmpdir);
    EXPECT(shg_mesh_write(m, bad), SHG_ERR_IO);
    EXPECT(shg_mesh_read(bad, &r), SHG_ERR_IO);
    CHECK(last_error_contains("none/cube.stl"), "names the file");
    sprintf(bad, "%s/grain.anm", tmpdir); /* not a mesh extension */
    EXPECT(shg_mesh_read(bad, &r), SHG_ERR_PARAM);
    {
        FILE *f;
        sprintf(bad, "%s/broken.obj", tmpdir);
        f = fopen(bad, "w");
        fputs("v 0 0 0\nv 1 0 0\nf 1 2 9\n", f);
        fclose(f);
        EXPECT(shg_mesh_read(bad, &r), SHG_ERR_PARSE);
    }
    EXPECT(shg_mesh_read(NULL, &r), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_mesh_read(path, NULL), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_mesh_write(NULL, path), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_mesh_write(m, NULL), SHG_ERR_NULL_ARGUMENT);
    CHECK(r == msent, "out untouched");

    /* triage: a clean cube is usable; the cube plus a small inside-out cube inside = a cavity */
    EXPECT(shg_triage_rules_default(&rules), SHG_OK);
    CHECK(rules.turn_outward == 1 && rules.allow_open_shell == 0 && rules.max_extra_body_fraction == 0.1, "defaults");
    EXPECT(shg_mesh_triage(m, NULL, &t), SHG_OK);
    EXPECT(shg_triage_counts_get(t, &tc), SHG_OK);
    CHECK(tc.usable == 1 && tc.vertices == 8 && tc.faces == 12 && tc.boundary_edges == 0 && tc.shell_faces == 12 &&
          tc.components == 1 && fabs(tc.shell_volume - 1.0) < 1e-15 && tc.outward == 1, "clean cube");
    CHECK(shg_triage_shell_len(t) == 12 && shg_triage_shell_len(NULL) == 0, "shell len");
    EXPECT(shg_triage_shell_copy_into(t, faces, 12), SHG_OK);
    for (i = 0; i < 12; i++) CHECK(faces[i] == i, "shell face %zu", i);
    EXPECT(shg_triage_shell_copy_into(t, faces, 11), SHG_ERR_BAD_SIZE);
    EXPECT(shg_triage_shell_copy_into(NULL, faces, 12), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_triage_reason(t, &why), SHG_OK);
    shg_string_free(why);
    EXPECT(shg_triage_reason(NULL, &why), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_triage_reason(t, NULL), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_triage_counts_get(NULL, &tc), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_triage_counts_get(t, NULL), SHG_ERR_NULL_ARGUMENT);
    shg_triage_free(t);
    shg_triage_free(NULL);

    for (i = 0; i < 24; i++) pos2[i] = CUBE_P[i];
    for (i = 0; i < 24; i++) pos2[24 + i] = 0.4 + 0.2 * CUBE_P[i];
    for (i = 0; i < 36; i++) tri2[i] = CUBE_T[i];
    for (i = 0; i < 12; i++) { /* inner cube, inward (a void) */
        tri2[36 + 3 * i] = 8 + CUBE_T[3 * i];
        tri2[36 + 3 * i + 1] = 8 + CUBE_T[3 * i + 2];
        tri2[36 + 3 * i + 2] = 8 + CUBE_T[3 * i + 1];
    }
    EXPECT(shg_mesh_new(pos2, 16, tri2, 24, &two), SHG_OK);
    EXPECT(shg_mesh_triage(two, &rules, &t), SHG_OK);
    EXPECT(shg_triage_counts_get(t, &tc), SHG_OK);
    CHECK(tc.usable == 1 && tc.components == 2 && tc.cavities == 1 && tc.shell_faces == 12, "cavity set aside (%zu %zu)",
          tc.components, tc.cavities);
    shg_triage_free(t);
    EXPECT(shg_mesh_outer_shell(two, NULL, &shell), SHG_OK);
    CHECK(shg_mesh_face_count(shell) == 12 && shg_mesh_vertex_count(shell) == 8, "shell alone");
    shg_mesh_free(shell);
    /* strict rule: any extra body above 0.1% of the volume makes it defective */
    rules.max_extra_body_fraction = 0.001;
    EXPECT(shg_mesh_triage(two, &rules, &t), SHG_OK);
    EXPECT(shg_triage_counts_get(t, &tc), SHG_OK);
    CHECK(tc.usable == 0, "defective under the strict rule");
    EXPECT(shg_triage_reason(t, &why), SHG_OK);
    EXPECT(shg_string_copy_into(why, buf, sizeof buf), SHG_OK);
    CHECK(strlen(buf) > 5, "reason: %s", buf);
    shg_string_free(why);
    shg_triage_free(t);
    shell = msent;
    EXPECT(shg_mesh_outer_shell(two, &rules, &shell), SHG_ERR_MESH);
    CHECK(shell == msent, "out untouched");
    rules.max_extra_body_fraction = NAN;
    t = tsent;
    EXPECT(shg_mesh_triage(two, &rules, &t), SHG_ERR_PARAM);
    EXPECT(shg_triage_rules_default(&rules), SHG_OK);
    rules.turn_outward = 2;
    EXPECT(shg_mesh_triage(two, &rules, &t), SHG_ERR_PARAM);
    EXPECT(shg_mesh_outer_shell(two, &rules, &shell), SHG_ERR_PARAM);
    CHECK(t == tsent && shell == msent, "outs untouched");
    EXPECT(shg_mesh_triage(NULL, NULL, &t), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_mesh_triage(two, NULL, NULL), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_mesh_outer_shell(NULL, NULL, &shell), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_mesh_outer_shell(two, NULL, NULL), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_triage_rules_default(NULL), SHG_ERR_NULL_ARGUMENT);
    /* an open cube: defective (a hole) */
    {
        shg_mesh *open = NULL;
        EXPECT(shg_mesh_new(CUBE_P, 8, CUBE_T, 11, &open), SHG_OK);
        EXPECT(shg_mesh_triage(open, NULL, &t), SHG_OK);
        EXPECT(shg_triage_counts_get(t, &tc), SHG_OK);
        CHECK(tc.usable == 0 && tc.boundary_edges == 3, "open cube: %zu boundary edges", tc.boundary_edges);
        shg_triage_free(t);
        EXPECT(shg_mesh_outer_shell(open, NULL, &shell), SHG_ERR_MESH);
        shg_mesh_free(open);
    }
    shg_mesh_free(two);
    shg_mesh_free(m);
}


static void test_descriptors(void) {
    double v[9] = {0};
    shg_coeffs *c = NULL;
    shg_mesh *m = ellipsoid_mesh(), *open = NULL;
    shg_descriptors d, keep;
    shg_measures mm;
    v[0] = sqrt(4 * M_PI) * 2.0; /* sphere of radius 2 */
    EXPECT(shg_coeffs_new(v, 9, SHG_FRAME_INPUT, &c), SHG_OK);
    EXPECT(shg_coeffs_descriptors(c, 4.0, &d), SHG_OK);
    CHECK(d.repr == SHG_REPR_SH, "repr");
    CHECK(rel(d.volume, 32.0 * M_PI / 3.0) < 1e-12, "SH volume %.17g", d.volume);
    CHECK(rel(d.area, 16.0 * M_PI) < 1e-9, "SH area %.17g", d.area);
    CHECK(fabs(d.sphericity - 1) < 1e-9 && fabs(d.mean_h - 0.5) < 1e-9 && fabs(d.mean_k - 0.25) < 1e-9 &&
              fabs(d.gauss_bonnet - 1) < 1e-9,
          "sphere: sphericity %g <H> %g <K> %g GB %g", d.sphericity, d.mean_h, d.mean_k, d.gauss_bonnet);
    CHECK(rel(d.semi_axes[0], 2.0) < 1e-9 && rel(d.semi_axes[2], 2.0) < 1e-9, "semi-axes");
    keep = d;
    EXPECT(shg_coeffs_descriptors(c, 0.5, &d), SHG_ERR_PARAM);
    EXPECT(shg_coeffs_descriptors(NULL, 4.0, &d), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_coeffs_descriptors(c, 4.0, NULL), SHG_ERR_NULL_ARGUMENT);
    CHECK(d.volume == keep.volume && d.area == keep.area && d.repr == keep.repr && d.roundness == keep.roundness, "untouched on failure"); /* fields: the struct has padding */
    shg_coeffs_free(c);
    v[2] = 20.0; /* r < 0 near a pole */
    EXPECT(shg_coeffs_new(v, 9, SHG_FRAME_INPUT, &c), SHG_OK);
    EXPECT(shg_coeffs_descriptors(c, 4.0, &d), SHG_ERR_NUMERIC);
    shg_coeffs_free(c);

    EXPECT(shg_mesh_descriptors(m, &d), SHG_OK);
    EXPECT(shg_mesh_measures(m, &mm), SHG_OK);
    CHECK(d.repr == SHG_REPR_MESH && rel(d.volume, mm.volume) < 1e-12 && rel(d.area, mm.area) < 1e-12, "mesh volume/area");
    CHECK(fabs(d.gauss_bonnet - 1) < 1e-9, "Gauss-Bonnet %.17g", d.gauss_bonnet);
    CHECK(d.convexity >= 1.0 && d.convexity < 1.001, "convexity %.17g", d.convexity);
    CHECK(d.ei > 0.74 && d.ei < 0.76 && d.fi > 0.66 && d.fi < 0.68, "EI %g FI %g", d.ei, d.fi);
    EXPECT(shg_mesh_new(CUBE_P, 8, CUBE_T, 11, &open), SHG_OK);
    keep = d;
    EXPECT(shg_mesh_descriptors(open, &d), SHG_ERR_MESH);
    EXPECT(shg_mesh_descriptors(NULL, &d), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_mesh_descriptors(m, NULL), SHG_ERR_NULL_ARGUMENT);
    CHECK(d.volume == keep.volume && d.area == keep.area && d.repr == keep.repr && d.roundness == keep.roundness, "untouched on failure"); /* fields: the struct has padding */
    shg_mesh_free(open);
    shg_mesh_free(m);
}

/* The tables the library exports (descriptor columns and units, DEM formats, defaults) and the
 * one frame transform. */
static void test_tables(void) {
    double vals[32], q[3] = {0.0, 0.0, 1.0}, p[3];
    size_t i, n = shg_descriptor_count();
    shg_descriptors d;
    shg_frame f;
    CHECK(n == 25, "shg_descriptor_count() = %zu", n);
    CHECK(strcmp(shg_descriptor_name(0), "volume") == 0 && strcmp(shg_descriptor_unit(0), "length^3") == 0, "column 0");
    CHECK(strcmp(shg_descriptor_name(11), "EI") == 0 && strcmp(shg_descriptor_unit(11), "1") == 0, "column 11");
    CHECK(strcmp(shg_descriptor_name(n - 1), "corner_fraction") == 0, "last column %s", shg_descriptor_name(n - 1));
    CHECK(shg_descriptor_name(n) == NULL && shg_descriptor_unit(n) == NULL, "past the end");
    for (i = 0; i < n; ++i)
        CHECK(shg_descriptor_name(i) != NULL && shg_descriptor_unit(i) != NULL, "column %zu", i);
    CHECK(shg_dem_format_count() == 5, "shg_dem_format_count() = %zu", shg_dem_format_count());
    CHECK(strcmp(shg_dem_format_name(SHG_DEM_LIGGGHTS), "liggghts") == 0 && strcmp(shg_dem_format_name(SHG_DEM_YADE), "yade") == 0 &&
              strcmp(shg_dem_format_name(SHG_DEM_MERCURYDPM), "mercurydpm") == 0 && shg_dem_format_name(5) == NULL,
          "DEM names");
    CHECK(shg_describe_oversampling_default() == 3.0, "describe oversampling %g", shg_describe_oversampling_default());
    CHECK(shg_fit_lmax_default() == 20 && shg_fit_lmax_default() <= shg_fit_lmax_max(), "lmax default %zu", shg_fit_lmax_default());
    CHECK(shg_fit_oversampling_default() == 2.0, "fit oversampling %g", shg_fit_oversampling_default());

    memset(&d, 0, sizeof d);
    memset(&f, 0, sizeof f);
    d.repr = SHG_REPR_SH;
    d.volume = 2.0;
    d.ei = 0.5;
    d.centroid[0] = 0.5;
    d.inscribed_center[1] = 0.25;
    d.corner_fraction = 0.125;
    EXPECT(shg_descriptors_values(&d, vals, n), SHG_OK);
    CHECK(vals[0] == 2.0 && vals[2] == 0.5 && vals[11] == 0.5 && vals[22] == 0.25 && vals[24] == 0.125, "values in column order");
    EXPECT(shg_descriptors_values(&d, vals, n - 1), SHG_ERR_BAD_SIZE);
    EXPECT(shg_descriptors_values(NULL, vals, n), SHG_ERR_NULL_ARGUMENT);
    /* a frame turned 90 degrees about z and moved by (1, 2, 3): local x is world y */
    f.centroid[0] = 1.0, f.centroid[1] = 2.0, f.centroid[2] = 3.0;
    f.rotation[1] = 1.0, f.rotation[3] = -1.0, f.rotation[8] = 1.0;
    EXPECT(shg_frame_to_world(&f, q, p), SHG_OK);
    CHECK(p[0] == 1.0 && p[1] == 2.0 && p[2] == 4.0, "to_world %g %g %g", p[0], p[1], p[2]);
    EXPECT(shg_frame_to_world(&f, q, q), SHG_OK);
    CHECK(q[2] == 4.0, "in place");
    EXPECT(shg_frame_to_world(NULL, q, p), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_descriptors_to_world(&d, &f), SHG_OK);
    CHECK(d.centroid[0] == 1.0 && d.centroid[1] == 2.5 && d.inscribed_center[0] == 0.75 && d.volume == 2.0, "descriptors to world");
    d.repr = 9;
    EXPECT(shg_descriptors_to_world(&d, &f), SHG_ERR_PARAM);
    EXPECT(shg_descriptors_to_world(&d, NULL), SHG_ERR_NULL_ARGUMENT);
}

static int file_exists(const char *dir, const char *name) {
    char p[600];
    FILE *f;
    sprintf(p, "%s/%s", dir, name);
    f = fopen(p, "r");
    if (f) fclose(f);
    return f != NULL;
}

static void test_dem(const shg_clump *sphere, const shg_clump *ellipsoid) {
    shg_dem_options *o = NULL;
    const shg_clump *both[2];
    const char *names[2] = {"sphere", "ellipsoid"}, *bad_names[2] = {"sphere", "two words"};
    const uint32_t tpl[3] = {0, 1, 1};
    const double pos[9] = {5, 5, 2, 5, 5, 6, 5, 5, 9}, quat[12] = {1, 0, 0, 0, 0, 0, 0, 1, 0.5, 0.5, 0.5, 0.5};
    const double far_pos[9] = {5, 5, 2, 5, 5, 6, 5, 5, 19}, bad_quat[12] = {2, 0, 0, 0, 0, 0, 0, 1, 0.5, 0.5, 0.5, 0.5};
    double nan_pos[9];
    char dir[512], folder[512];
    size_t files = 77;
    both[0] = sphere;
    both[1] = ellipsoid;
    EXPECT(shg_dem_options_new(&o), SHG_OK);
    EXPECT(shg_dem_options_new(NULL), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_dem_options_set_format(o, 5), SHG_ERR_PARAM);
    EXPECT(shg_dem_options_set_format(NULL, SHG_DEM_YADE), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_dem_options_set_density(o, -1.0), SHG_ERR_PARAM);
    EXPECT(shg_dem_options_set_density(o, 2650.0), SHG_OK);
    EXPECT(shg_dem_options_set_box(o, 10, 0, 10), SHG_ERR_PARAM);
    EXPECT(shg_dem_options_set_steps(o, 0), SHG_ERR_PARAM);
    EXPECT(shg_dem_options_set_steps(o, 1000), SHG_OK);
    EXPECT(shg_dem_options_set_young(o, NAN), SHG_ERR_PARAM);
    EXPECT(shg_dem_options_set_young(o, 5e7), SHG_OK);
    EXPECT(shg_dem_options_set_poisson(o, 0.5), SHG_ERR_PARAM);
    EXPECT(shg_dem_options_set_poisson(o, 0.3), SHG_OK);
    EXPECT(shg_dem_options_set_friction(o, -0.1), SHG_ERR_PARAM);
    EXPECT(shg_dem_options_set_friction(o, 0.5), SHG_OK);
    EXPECT(shg_dem_options_set_restitution(o, 0.0), SHG_ERR_PARAM);
    EXPECT(shg_dem_options_set_restitution(o, 0.5), SHG_OK);
    EXPECT(shg_dem_options_set_rolling_friction(o, NAN), SHG_ERR_PARAM);
    EXPECT(shg_dem_options_set_rolling_friction(NULL, 0.0), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_dem_options_set_rolling_friction(o, 0.0), SHG_OK);
    EXPECT(shg_dem_options_set_settle_ke(o, 1.0), SHG_ERR_PARAM);
    EXPECT(shg_dem_options_set_settle_ke(o, 1e-3), SHG_OK);
    EXPECT(shg_dem_options_set_solid_fraction(o, 1.5), SHG_ERR_PARAM);
    EXPECT(shg_dem_options_set_solid_fraction(o, 0.55), SHG_OK);
    EXPECT(shg_dem_options_set_solid_fraction(o, 0.0), SHG_OK); /* cleared */
    EXPECT(shg_dem_options_set_units(o, 4), SHG_ERR_PARAM);
    EXPECT(shg_dem_options_set_units(o, SHG_UNITS_MM), SHG_OK);
    EXPECT(shg_dem_options_set_units(o, SHG_UNITS_M), SHG_OK);
    EXPECT(shg_dem_options_set_seed(o, 5), SHG_OK);
    EXPECT(shg_dem_options_set_seed(NULL, 5), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_dem_options_set_dem_computes_mass(o, 0), SHG_OK);
    EXPECT(shg_dem_options_set_dem_computes_mass(NULL, 0), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_dem_options_set_assembly(o, 4), SHG_OK);
    EXPECT(shg_dem_options_set_assembly(NULL, 4), SHG_ERR_NULL_ARGUMENT);
    /* LIGGGHTS: two templates and the script */
    EXPECT(shg_dem_options_set_format(o, SHG_DEM_LIGGGHTS), SHG_OK);
    sprintf(dir, "%s/dem_liggghts", tmpdir);
    EXPECT(shg_dem_export(both, names, 2, o, dir, &files), SHG_OK);
    CHECK(files == 3 && file_exists(dir, "in.liggghts"), "liggghts: %lu files", (unsigned long)files);
    /* names may be NULL; bad names, no clumps and NULLs fail without touching the count */
    sprintf(dir, "%s/dem_lammps", tmpdir);
    EXPECT(shg_dem_options_set_format(o, SHG_DEM_LAMMPS), SHG_OK);
    EXPECT(shg_dem_export(both, NULL, 2, o, dir, &files), SHG_OK);
    CHECK(files == 3 && file_exists(dir, "in.lammps") && file_exists(dir, "templates/0000_clump_0000.mol"), "lammps: %lu files", (unsigned long)files);
    files = 77;
    EXPECT(shg_dem_export(both, bad_names, 2, o, dir, &files), SHG_ERR_PARAM);
    EXPECT(shg_dem_export(both, names, 0, o, dir, &files), SHG_ERR_EMPTY);
    EXPECT(shg_dem_export(NULL, names, 2, o, dir, &files), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_dem_export(both, names, 2, NULL, dir, &files), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_dem_export(both, names, 2, o, NULL, &files), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_dem_export(both, names, 2, o, dir, NULL), SHG_ERR_NULL_ARGUMENT);
    CHECK(files == 77, "count untouched on failure");
    /* a box too small for the lattice */
    EXPECT(shg_dem_options_set_box(o, 1, 1, 1), SHG_OK);
    EXPECT(shg_dem_export(both, names, 2, o, dir, &files), SHG_ERR_PARAM);
    CHECK(last_error_contains("holds only"), "says how many fit");
    /* grains placed by the host (YADE, PFC and MercuryDPM use them) */
    EXPECT(shg_dem_options_set_box(o, 10, 10, 10), SHG_OK);
    EXPECT(shg_dem_options_set_assembly(o, 0), SHG_OK);
    EXPECT(shg_dem_options_set_format(o, SHG_DEM_YADE), SHG_OK);
    EXPECT(shg_dem_options_set_placements(o, tpl, pos, quat, 3), SHG_OK);
    sprintf(dir, "%s/dem_yade", tmpdir);
    EXPECT(shg_dem_export(both, names, 2, o, dir, &files), SHG_OK);
    CHECK(files == 1 && file_exists(dir, "yade_run.py"), "yade: %lu files", (unsigned long)files);
    EXPECT(shg_dem_options_set_format(o, SHG_DEM_PFC), SHG_OK);
    EXPECT(shg_dem_export(both, names, 2, o, dir, &files), SHG_OK);
    CHECK(files == 1 && file_exists(dir, "pfc_run.p3dat"), "pfc: %lu files", (unsigned long)files);
    EXPECT(shg_dem_options_set_format(o, SHG_DEM_MERCURYDPM), SHG_OK);
    EXPECT(shg_dem_export(both, names, 2, o, dir, &files), SHG_OK);
    /* per template 4 files in each of MercuryDPM's two spellings, the assembly, the driver */
    CHECK(files == 18 && file_exists(dir, "templates/mercury_assembly.txt") && file_exists(dir, "templates/ellipsoid/clump/clump.txt"),
          "mercurydpm: %lu files", (unsigned long)files);
    EXPECT(shg_dem_options_set_assembly(o, 2), SHG_OK);
    EXPECT(shg_dem_export(both, names, 2, o, dir, &files), SHG_ERR_MISMATCH);
    EXPECT(shg_dem_options_set_assembly(o, 0), SHG_OK);
    EXPECT(shg_dem_options_set_placements(o, tpl, far_pos, quat, 3), SHG_OK);
    EXPECT(shg_dem_export(both, names, 2, o, dir, &files), SHG_ERR_PARAM);
    CHECK(last_error_contains("outside the box"), "outside the box");
    EXPECT(shg_dem_options_set_placements(o, tpl, pos, bad_quat, 3), SHG_OK);
    EXPECT(shg_dem_export(both, names, 2, o, dir, &files), SHG_ERR_PARAM);
    CHECK(last_error_contains("unit quaternion"), "unit quaternion");
    EXPECT(shg_dem_export(both, names, 1, o, dir, &files), SHG_ERR_PARAM); /* template 1 of 1 */
    memcpy(nan_pos, pos, sizeof nan_pos);
    nan_pos[4] = NAN;
    EXPECT(shg_dem_options_set_placements(o, tpl, nan_pos, quat, 3), SHG_ERR_PARAM);
    EXPECT(shg_dem_options_set_placements(o, NULL, pos, quat, 3), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_dem_options_set_placements(NULL, tpl, pos, quat, 3), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_dem_options_set_placements(o, NULL, NULL, NULL, 0), SHG_OK); /* cleared */
    /* from the clump folder, as `shgrain export-dem` */
    EXPECT(shg_dem_options_set_format(o, SHG_DEM_LIGGGHTS), SHG_OK);
    sprintf(folder, "%s/clumps", tmpdir);
    sprintf(dir, "%s/dem_folder", tmpdir);
    EXPECT(shg_dem_export_folder(folder, o, dir, &files), SHG_OK);
    CHECK(files == 3 && file_exists(dir, "in.liggghts"), "folder: %lu files", (unsigned long)files);
    sprintf(folder, "%s/no/such/dir", tmpdir);
    EXPECT(shg_dem_export_folder(folder, o, dir, &files), SHG_ERR_IO);
    EXPECT(shg_dem_export_folder(NULL, o, dir, &files), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_dem_export_folder(folder, NULL, dir, &files), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_dem_export_folder(folder, o, NULL, &files), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_dem_export_folder(folder, o, dir, NULL), SHG_ERR_NULL_ARGUMENT);
    shg_dem_options_free(o);
    shg_dem_options_free(NULL);
}

/* A population of 30 grains at lmax 2: sizes R = 1..3.9 and two shape modes. */
static shg_population *make_population(void) {
    shg_population *p = NULL;
    size_t k, j;
    if (shg_population_new(&p) != SHG_OK) abort();
    for (k = 0; k < 30; k++) {
        double v[9], r = 1.0 + 0.1 * (double)k;
        shg_coeffs *c = NULL;
        char name[32];
        v[0] = sqrt(4.0 * M_PI) * r;
        v[1] = v[2] = v[3] = 0.0;
        for (j = 4; j < 9; j++) v[j] = r * (0.05 * sin(0.7 * (double)(k * (j - 3))) + 0.02 * cos(1.3 * (double)k) * (double)(j % 2));
        sprintf(name, "grain_%02lu", (unsigned long)k);
        if (shg_coeffs_new(v, 9, SHG_FRAME_PRINCIPAL, &c) != SHG_OK || shg_population_push(p, name, c) != SHG_OK) abort();
        shg_coeffs_free(c);
    }
    return p;
}

/* The coefficients of every grain, concatenated (caller frees). */
static double *population_values(const shg_population *p, size_t *n) {
    size_t i, len = shg_population_len(p);
    double *all = malloc(sizeof(double) * 9 * (len ? len : 1));
    for (i = 0; i < len; i++) {
        shg_coeffs *c = NULL;
        if (shg_population_get(p, i, &c) != SHG_OK || shg_coeffs_copy_into(c, all + 9 * i, 9) != SHG_OK) abort();
        shg_coeffs_free(c);
    }
    *n = len;
    return all;
}

static void test_population(void) {
    shg_population *p = make_population(), *back = NULL, *empty = NULL, *sentinel = (shg_population *)&passed;
    shg_coeffs *c = NULL, *c1 = NULL, *csent = (shg_coeffs *)&passed;
    shg_string *name = NULL;
    char path[512], bad[512], buf[64];
    double *a, *b, one[4] = {3.5, 0, 0, 0};
    size_t na, nb;
    CHECK(shg_population_len(p) == 30 && shg_population_len(NULL) == 0, "len %lu", (unsigned long)shg_population_len(p));
    EXPECT(shg_population_name(p, 7, &name), SHG_OK);
    EXPECT(shg_string_copy_into(name, buf, sizeof buf), SHG_OK);
    CHECK(strcmp(buf, "grain_07") == 0, "name %s", buf);
    shg_string_free(name);
    EXPECT(shg_population_get(p, 30, &c), SHG_ERR_PARAM);
    CHECK(last_error_contains("30") && c == NULL, "names the index");
    EXPECT(shg_population_name(p, 99, &name), SHG_ERR_PARAM);
    EXPECT(shg_population_get(NULL, 0, &c), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_population_get(p, 0, NULL), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_population_name(p, 0, NULL), SHG_ERR_NULL_ARGUMENT);
    /* pushing: bad names, other lmax, NULLs */
    EXPECT(shg_population_get(p, 0, &c), SHG_OK);
    EXPECT(shg_population_push(p, "a,b", c), SHG_ERR_PARAM);
    EXPECT(shg_population_push(p, "", c), SHG_ERR_PARAM);
    EXPECT(shg_population_push(p, NULL, c), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_population_push(p, "x", NULL), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_population_push(NULL, "x", c), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_coeffs_new(one, 4, SHG_FRAME_PRINCIPAL, &c1), SHG_OK);
    EXPECT(shg_population_push(p, "lmax1", c1), SHG_ERR_MISMATCH);
    CHECK(shg_population_len(p) == 30, "nothing pushed on failure");
    shg_coeffs_free(c1);
    shg_coeffs_free(c);
    /* an empty population */
    EXPECT(shg_population_new(&empty), SHG_OK);
    EXPECT(shg_population_new(NULL), SHG_ERR_NULL_ARGUMENT);
    CHECK(shg_population_len(empty) == 0, "empty");
    c = csent;
    EXPECT(shg_population_get(empty, 0, &c), SHG_ERR_EMPTY);
    CHECK(c == csent, "out untouched");
    sprintf(path, "%s/empty.csv", tmpdir);
    EXPECT(shg_population_write(empty, path), SHG_ERR_EMPTY);
    shg_population_free(empty);
    shg_population_free(NULL);
    /* CSV + sidecar round trip, bit for bit */
    sprintf(path, "%s/population.csv", tmpdir);
    EXPECT(shg_population_write(p, path), SHG_OK);
    EXPECT(shg_population_write(NULL, path), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_population_write(p, NULL), SHG_ERR_NULL_ARGUMENT);
    sprintf(bad, "%s/no/such/dir/p.csv", tmpdir);
    EXPECT(shg_population_write(p, bad), SHG_ERR_IO);
    EXPECT(shg_population_read(path, &back), SHG_OK);
    a = population_values(p, &na);
    b = population_values(back, &nb);
    CHECK(na == nb && memcmp(a, b, sizeof(double) * 9 * na) == 0, "CSV round trip");
    free(a);
    free(b);
    shg_population_free(back);
    back = sentinel;
    EXPECT(shg_population_read(bad, &back), SHG_ERR_IO);
    EXPECT(shg_population_read(NULL, &back), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_population_read(path, NULL), SHG_ERR_NULL_ARGUMENT);
    CHECK(back == sentinel, "out untouched");
    shg_population_free(p);
}

static void test_model(void) {
    shg_population *p = make_population(), *v1 = NULL, *v2 = NULL, *v3 = NULL;
    shg_model_options *o = NULL;
    shg_model *m = NULL, *back = NULL, *parsed = NULL, *msent = (shg_model *)&passed;
    shg_string *json = NULL, *name = NULL;
    char path[512], bad[512], buf[64], *text;
    double *a, *b, *c;
    size_t na, nb, nc, len;
    EXPECT(shg_model_options_new(&o), SHG_OK);
    EXPECT(shg_model_options_new(NULL), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_model_options_set_kind(o, 9), SHG_ERR_PARAM);
    EXPECT(shg_model_options_set_kind(NULL, SHG_MODEL_KDE), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_model_options_set_variance(o, 1.5), SHG_ERR_PARAM);
    EXPECT(shg_model_options_set_variance(o, 0.99), SHG_OK);
    EXPECT(shg_model_options_set_components(o, 0), SHG_ERR_PARAM);
    EXPECT(shg_model_options_set_folds(o, 1), SHG_ERR_PARAM);
    EXPECT(shg_model_options_set_folds(o, 4), SHG_OK);
    EXPECT(shg_model_options_set_clusters_auto(o), SHG_OK);
    EXPECT(shg_model_options_set_clusters_auto(NULL), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_model_options_set_clusters(o, 0), SHG_OK);
    EXPECT(shg_model_options_set_clusters(NULL, 0), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_model_options_set_size_joint(o, 0), SHG_OK);
    EXPECT(shg_model_options_set_size_joint(NULL, 0), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_model_options_set_seed(o, 7), SHG_OK);
    EXPECT(shg_model_options_set_seed(NULL, 7), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_model_options_set_kind(o, SHG_MODEL_GAUSSIAN), SHG_OK);
    EXPECT(shg_model_options_set_components(o, 2), SHG_OK);
    EXPECT(shg_model_fit(p, o, &m), SHG_OK);
    CHECK(shg_model_lmax(m) == 2 && shg_model_component_count(m) == 2, "lmax %lu m %lu",
          (unsigned long)shg_model_lmax(m), (unsigned long)shg_model_component_count(m));
    CHECK(shg_model_lmax(NULL) == 0 && shg_model_component_count(NULL) == 0, "NULL getters");
    EXPECT(shg_model_fit(NULL, o, &m), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_model_fit(p, NULL, &m), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_model_fit(p, o, NULL), SHG_ERR_NULL_ARGUMENT);
    {
        /* a Gaussian mixture of 40 clusters cannot be fitted to 30 grains */
        shg_model *none = msent;
        EXPECT(shg_model_options_set_clusters(o, 40), SHG_OK);
        CHECK(shg_model_fit(p, o, &none) != SHG_OK && none == msent, "40 clusters on 30 grains");
        EXPECT(shg_model_options_set_clusters(o, 0), SHG_OK);
    }
    /* sampling: the same seed gives the same bytes; names virtual_<i> */
    EXPECT(shg_model_sample(m, 50, 3, &v1), SHG_OK);
    EXPECT(shg_model_sample(m, 50, 3, &v2), SHG_OK);
    EXPECT(shg_model_sample(m, 50, 4, &v3), SHG_OK);
    a = population_values(v1, &na);
    b = population_values(v2, &nb);
    c = population_values(v3, &nc);
    CHECK(na == 50 && nb == 50 && memcmp(a, b, sizeof(double) * 9 * na) == 0, "same seed, same grains");
    CHECK(memcmp(a, c, sizeof(double) * 9 * na) != 0, "another seed, other grains");
    CHECK(a[0] > sqrt(4.0 * M_PI) * 0.5 && a[0] < sqrt(4.0 * M_PI) * 6.0, "size in range: c0 %g", a[0]);
    EXPECT(shg_population_name(v1, 49, &name), SHG_OK);
    EXPECT(shg_string_copy_into(name, buf, sizeof buf), SHG_OK);
    CHECK(strcmp(buf, "virtual_49") == 0, "name %s", buf);
    shg_string_free(name);
    EXPECT(shg_model_sample(m, 0, 3, &v3), SHG_ERR_EMPTY);
    EXPECT(shg_model_sample(NULL, 5, 3, &v3), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_model_sample(m, 5, 3, NULL), SHG_ERR_NULL_ARGUMENT);
    free(b);
    free(c);
    /* file and JSON round trips sample the same grains */
    sprintf(path, "%s/model.json", tmpdir);
    EXPECT(shg_model_write(m, path), SHG_OK);
    EXPECT(shg_model_write(NULL, path), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_model_write(m, NULL), SHG_ERR_NULL_ARGUMENT);
    sprintf(bad, "%s/no/such/dir/model.json", tmpdir);
    EXPECT(shg_model_write(m, bad), SHG_ERR_IO);
    EXPECT(shg_model_read(path, &back), SHG_OK);
    shg_population_free(v2);
    v2 = NULL;
    EXPECT(shg_model_sample(back, 50, 3, &v2), SHG_OK);
    b = population_values(v2, &nb);
    CHECK(nb == 50 && memcmp(a, b, sizeof(double) * 9 * na) == 0, "file round trip samples the same grains");
    free(b);
    EXPECT(shg_model_to_json(m, &json), SHG_OK);
    EXPECT(shg_model_to_json(NULL, &json), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_model_to_json(m, NULL), SHG_ERR_NULL_ARGUMENT);
    len = shg_string_len(json);
    text = malloc(len + 1);
    EXPECT(shg_string_copy_into(json, text, len + 1), SHG_OK);
    EXPECT(shg_model_parse(text, len, &parsed), SHG_OK);
    shg_population_free(v3);
    v3 = NULL;
    EXPECT(shg_model_sample(parsed, 50, 3, &v3), SHG_OK);
    c = population_values(v3, &nc);
    CHECK(nc == 50 && memcmp(a, c, sizeof(double) * 9 * na) == 0, "JSON round trip samples the same grains");
    free(c);
    shg_model_free(back);
    back = msent;
    EXPECT(shg_model_parse(text, len / 2, &back), SHG_ERR_PARSE);
    EXPECT(shg_model_parse("{\"format\": 1}", 13, &back), SHG_ERR_PARSE);
    EXPECT(shg_model_parse(NULL, 5, &back), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_model_parse(text, len, NULL), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_model_read(bad, &back), SHG_ERR_IO);
    EXPECT(shg_model_read(NULL, &back), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_model_read(path, NULL), SHG_ERR_NULL_ARGUMENT);
    CHECK(back == msent, "out untouched");
    free(text);
    free(a);
    shg_string_free(json);
    shg_model_free(parsed);
    shg_model_free(NULL);
    shg_population_free(v1);
    shg_population_free(v2);
    shg_population_free(v3);
    shg_model_options_free(o);
    shg_model_options_free(NULL);
    shg_population_free(p);
    shg_model_free(m);
}

static void test_clump(void) {
    shg_mesh *sph = NULL, *ell = ellipsoid_mesh(), *open = NULL;
    shg_clump_options *o = NULL;
    shg_clump *c1 = NULL, *ce = NULL, *csent = (shg_clump *)&passed;
    shg_clump_quality q, keep;
    double s4[4], *se;
    char path[512], bad[512];
    size_t i, n;
    EXPECT(shg_clump_options_new(&o), SHG_OK);
    EXPECT(shg_clump_options_new(NULL), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_clump_options_set_method(o, 7), SHG_ERR_PARAM);
    EXPECT(shg_clump_options_set_method(NULL, SHG_CLUMP_EDT), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_clump_options_set_method(o, SHG_CLUMP_EDT), SHG_OK);
    EXPECT(shg_clump_options_set_method(o, SHG_CLUMP_COVERAGE), SHG_OK);
    EXPECT(shg_clump_options_set_spheres(o, 0), SHG_ERR_PARAM);
    EXPECT(shg_clump_options_set_max_volume_error(o, -0.1), SHG_ERR_PARAM);
    EXPECT(shg_clump_options_set_max_volume_error(o, 0.05), SHG_OK);
    EXPECT(shg_clump_options_set_max_surface_error(o, NAN), SHG_ERR_PARAM);
    EXPECT(shg_clump_options_set_max_surface_error(o, 0.05), SHG_OK);
    EXPECT(shg_clump_options_set_min_radius(o, -1.0), SHG_ERR_PARAM);
    EXPECT(shg_clump_options_set_min_radius(o, 0.0), SHG_OK);
    EXPECT(shg_clump_options_set_equal_radius(o, 0), SHG_OK);
    EXPECT(shg_clump_options_set_equal_radius(NULL, 0), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_clump_options_set_voxels(o, 4), SHG_ERR_PARAM);
    EXPECT(shg_clump_options_set_voxels(o, 32), SHG_OK);
    EXPECT(shg_clump_options_set_max_spheres(o, 0), SHG_ERR_PARAM);
    EXPECT(shg_clump_options_set_max_spheres(o, 500), SHG_OK);
    EXPECT(shg_clump_options_set_spheres(o, 1), SHG_OK);
    /* a sphere: one sphere of (nearly) its radius at its centre */
    EXPECT(shg_mesh_new_geodesic_sphere(12, &sph), SHG_OK);
    EXPECT(shg_mesh_clump(sph, o, &c1), SHG_OK);
    CHECK(shg_clump_sphere_count(c1) == 1 && shg_clump_sphere_count(NULL) == 0, "one sphere");
    EXPECT(shg_clump_copy_spheres(c1, 0, s4, 4), SHG_OK);
    CHECK(fabs(s4[0]) < 1e-9 && fabs(s4[1]) < 1e-9 && fabs(s4[2]) < 1e-9, "centred %g %g %g", s4[0], s4[1], s4[2]);
    CHECK(s4[3] > 0.95 && s4[3] <= 1.0, "radius %.17g", s4[3]);
    EXPECT(shg_clump_get_quality(c1, &q), SHG_OK);
    CHECK(q.n_spheres == 1 && q.r_min == s4[3] && q.r_max == s4[3] && fabs(q.volume_error) < 0.1, "quality: %lu spheres, volume error %g",
          (unsigned long)q.n_spheres, q.volume_error);
    CHECK(q.volume_error_bound >= 0 && q.volume_error_bound < 1e-9, "bound %g (one ball: exact)", q.volume_error_bound);
    /* the ellipsoid (coverage spheres may reach past the surface): 10 spheres centred in its box */
    EXPECT(shg_clump_options_set_spheres(o, 10), SHG_OK);
    EXPECT(shg_mesh_clump(ell, o, &ce), SHG_OK);
    n = shg_clump_sphere_count(ce);
    CHECK(n >= 2 && n <= 10, "%lu spheres", (unsigned long)n);
    se = malloc(sizeof(double) * 4 * n);
    EXPECT(shg_clump_copy_spheres(ce, 1, se, 4 * n), SHG_OK);
    for (i = 0; i < n; i++)
        CHECK(fabs(se[4 * i] - 3) < 1.0 && fabs(se[4 * i + 1] + 1) < 1.5 && fabs(se[4 * i + 2] - 0.5) < 2.0 && se[4 * i + 3] < 2.0,
              "sphere %lu (%g %g %g r %g): centre outside the ellipsoid's box", (unsigned long)i, se[4 * i], se[4 * i + 1],
              se[4 * i + 2], se[4 * i + 3]);
    se[0] = -7;
    EXPECT(shg_clump_copy_spheres(ce, 0, se, 4 * n - 1), SHG_ERR_BAD_SIZE);
    CHECK(se[0] == -7, "nothing written on failure");
    EXPECT(shg_clump_copy_spheres(ce, 0, NULL, 4 * n), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_clump_copy_spheres(NULL, 0, se, 4 * n), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_clump_get_quality(ce, &q), SHG_OK);
    CHECK(q.n_spheres == n && q.r_min <= q.r_max && fabs(q.volume_error) < 0.2 && q.surface_mean > 0 &&
              q.surface_mean <= q.surface_max,
          "ellipsoid quality: volume error %g, surface %g / %g", q.volume_error, q.surface_mean, q.surface_max);
    /* the template's body frame (union principal axes, descending moments) in the input frame:
       for the 1 x 1.5 x 2 ellipsoid at (3, -1, 0.5) about that centre, axes ±x, ±y, ±z (the
       template's sign rule holds in the grain's principal frame, not in the input frame) */
    {
        double pc[3] = {-7, -7, -7}, pr[9], dot;
        size_t a, b, k;
        EXPECT(shg_clump_template_pose(ce, pc, pr), SHG_OK);
        CHECK(fabs(pc[0] - 3) < 0.2 && fabs(pc[1] + 1) < 0.2 && fabs(pc[2] - 0.5) < 0.2, "pose centre %g %g %g", pc[0], pc[1], pc[2]);
        for (a = 0; a < 3; a++) {
            CHECK(fabs(pr[4 * a]) > 0.9, "body axis %lu along input axis %lu: %g", (unsigned long)a, (unsigned long)a, pr[4 * a]);
            for (b = 0; b < 3; b++) {
                for (dot = 0, k = 0; k < 3; k++) dot += pr[3 * a + k] * pr[3 * b + k];
                CHECK(fabs(dot - (a == b)) < 1e-12, "pose rows %lu.%lu = %.17g", (unsigned long)a, (unsigned long)b, dot);
            }
        }
        CHECK(fabs(pr[0] * (pr[4] * pr[8] - pr[5] * pr[7]) - pr[1] * (pr[3] * pr[8] - pr[5] * pr[6]) + pr[2] * (pr[3] * pr[7] - pr[4] * pr[6]) - 1) < 1e-12,
              "pose is a proper rotation");
        pc[0] = -7;
        EXPECT(shg_clump_template_pose(ce, pc, NULL), SHG_ERR_NULL_ARGUMENT);
        EXPECT(shg_clump_template_pose(ce, NULL, pr), SHG_ERR_NULL_ARGUMENT);
        EXPECT(shg_clump_template_pose(NULL, pc, pr), SHG_ERR_NULL_ARGUMENT);
        CHECK(pc[0] == -7, "nothing written on failure");
    }
    keep = q;
    EXPECT(shg_clump_get_quality(NULL, &q), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_clump_get_quality(ce, NULL), SHG_ERR_NULL_ARGUMENT);
    CHECK(q.volume == keep.volume && q.n_spheres == keep.n_spheres, "untouched on failure");
    free(se);
    /* bad meshes and arguments */
    EXPECT(shg_mesh_new(CUBE_P, 8, CUBE_T, 11, &open), SHG_OK);
    {
        shg_clump *none = csent;
        EXPECT(shg_mesh_clump(open, o, &none), SHG_ERR_MESH);
        EXPECT(shg_mesh_clump(NULL, o, &none), SHG_ERR_NULL_ARGUMENT);
        EXPECT(shg_mesh_clump(sph, NULL, &none), SHG_ERR_NULL_ARGUMENT);
        EXPECT(shg_mesh_clump(sph, o, NULL), SHG_ERR_NULL_ARGUMENT);
        EXPECT(shg_clump_options_set_min_radius(o, 5.0), SHG_OK);
        EXPECT(shg_mesh_clump(sph, o, &none), SHG_ERR_PARAM);
        CHECK(last_error_contains("radius") && none == csent, "thinner than min radius");
        EXPECT(shg_clump_options_set_min_radius(o, 0.0), SHG_OK);
    }
    /* clump files */
    sprintf(path, "%s/clumps", tmpdir);
    mkdir(path, 0755);
    sprintf(path, "%s/clumps/sphere.txt", tmpdir);
    EXPECT(shg_clump_write(c1, 0, path), SHG_OK);
    sprintf(path, "%s/clumps/ellipsoid.txt", tmpdir);
    EXPECT(shg_clump_write(ce, 0, path), SHG_OK);
    sprintf(bad, "%s/no/such/dir/c.txt", tmpdir);
    EXPECT(shg_clump_write(ce, 0, bad), SHG_ERR_IO);
    EXPECT(shg_clump_write(NULL, 0, path), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_clump_write(ce, 1, NULL), SHG_ERR_NULL_ARGUMENT);
    test_dem(c1, ce);
    shg_clump_free(c1);
    shg_clump_free(ce);
    shg_clump_free(NULL);
    shg_clump_options_free(o);
    shg_clump_options_free(NULL);
    shg_mesh_free(open);
    shg_mesh_free(sph);
    shg_mesh_free(ell);
}

/* Independent handles from several threads at once. */
static void *worker(void *arg) {
    size_t n = (size_t)arg, k;
    int *ok = malloc(sizeof *ok);
    *ok = 1;
    for (k = 0; k < 20; k++) {
        shg_mesh *m = NULL;
        shg_measures mm;
        if (shg_mesh_new_geodesic_sphere(n, &m) != SHG_OK || shg_mesh_measures(m, &mm) != SHG_OK ||
            shg_mesh_face_count(m) != 20 * n * n)
            *ok = 0;
        if (shg_mesh_new(CUBE_P, 8, CUBE_T, 0, NULL) != SHG_ERR_NULL_ARGUMENT || !last_error_contains("out_mesh"))
            *ok = 0; /* the last error is per thread */
        shg_mesh_free(m);
    }
    return ok;
}

static void test_overlaps(void) {
    shg_mesh *a = NULL, *b = NULL;
    const shg_mesh *both[2];
    size_t count = 7, first[2] = {7, 7};
    const double r[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    const double far[3] = {5, 0, 0}, near[3] = {1.5, 0, 0};
    EXPECT(shg_mesh_new_geodesic_sphere(4, &a), SHG_OK);
    EXPECT(shg_mesh_new_geodesic_sphere(4, &b), SHG_OK);
    EXPECT(shg_mesh_transform(b, r, far), SHG_OK);
    both[0] = a;
    both[1] = b;
    EXPECT(shg_mesh_count_overlaps(both, 2, &count, first), SHG_OK);
    CHECK(count == 0 && first[0] == (size_t)-1 && first[1] == (size_t)-1, "separated spheres overlap: %lu", (unsigned long)count);
    shg_mesh_free(b);
    b = NULL;
    EXPECT(shg_mesh_new_geodesic_sphere(4, &b), SHG_OK);
    EXPECT(shg_mesh_transform(b, r, near), SHG_OK);
    both[1] = b;
    EXPECT(shg_mesh_count_overlaps(both, 2, &count, first), SHG_OK);
    CHECK(count == 1 && first[0] == 0 && first[1] == 1, "overlapping spheres: %lu", (unsigned long)count);
    count = 7;
    EXPECT(shg_mesh_count_overlaps(NULL, 2, &count, first), SHG_ERR_NULL_ARGUMENT);
    EXPECT(shg_mesh_count_overlaps(both, 2, NULL, first), SHG_ERR_NULL_ARGUMENT);
    CHECK(count == 7, "output written on failure");
    EXPECT(shg_mesh_count_overlaps(NULL, 0, &count, first), SHG_OK);
    CHECK(count == 0, "empty set");
    shg_mesh_free(a);
    shg_mesh_free(b);
}

static void test_threads(void) {
    pthread_t t[4];
    size_t i;
    for (i = 0; i < 4; i++) pthread_create(&t[i], NULL, worker, (void *)(i + 2));
    for (i = 0; i < 4; i++) {
        void *res;
        pthread_join(t[i], &res);
        CHECK(*(int *)res, "thread %zu", i);
        free(res);
    }
}

int main(int argc, char **argv) {
    if (argc > 1) tmpdir = argv[1];
    test_version();
    test_last_error_and_panic();
    test_mesh();
    test_coeffs();
    test_frame();
    test_fit();
    test_anm_and_reconstruct();
    test_io_and_triage();
    test_descriptors();
    test_tables();
    test_overlaps();
    test_population();
    test_model();
    test_clump();
    test_threads();
    printf("%d passed, %d failed\n", passed, failed);
    return failed == 0 ? 0 : 1;
}
