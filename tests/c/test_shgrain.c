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

int main(void) {
    test_version();
    test_last_error_and_panic();
    test_mesh();
    test_coeffs();
    test_threads();
    printf("%d passed, %d failed\n", passed, failed);
    return failed == 0 ? 0 : 1;
}
