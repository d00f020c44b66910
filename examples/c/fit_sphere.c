/* Fit SH coefficients to a mesh through the shgrain C ABI, then rebuild the surface.
 * Build: cc -Iinclude examples/c/fit_sphere.c -Ltarget/release -lshgrain -o fit_sphere */
#include "shgrain.h"

#include <stdio.h>

static int fail(shg_status st) {
    char msg[512];
    shg_last_error(msg, sizeof msg);
    fprintf(stderr, "shgrain: %s: %s\n", shg_status_name(st), msg);
    return 1;
}

int main(void) {
    shg_mesh *mesh = NULL, *surface = NULL;
    shg_fit_options *opts = NULL;
    shg_fit *fit = NULL;
    shg_coeffs *coeffs = NULL;
    shg_measures m;
    double c[16];
    shg_status st;

    if (shg_abi_version() != SHG_ABI_VERSION) return fail(SHG_ERR_MISMATCH);
    /* Any closed outward mesh: here a geodesic sphere (positions double[3nv], triangles uint32_t[3nf]
     * would come from shg_mesh_new). */
    if ((st = shg_mesh_new_geodesic_sphere(16, &mesh)) != SHG_OK) return fail(st);
    if ((st = shg_fit_options_new(&opts)) != SHG_OK) return fail(st);
    if ((st = shg_fit_options_set_lmax(opts, 3)) != SHG_OK) return fail(st);
    if ((st = shg_fit_mesh(mesh, opts, &fit)) != SHG_OK) return fail(st);
    if ((st = shg_fit_coeffs(fit, &coeffs)) != SHG_OK) return fail(st);
    if ((st = shg_coeffs_copy_into(coeffs, c, 16)) != SHG_OK) return fail(st);
    if ((st = shg_coeffs_reconstruct(coeffs, 8, &surface)) != SHG_OK) return fail(st);
    if ((st = shg_mesh_measures(surface, &m)) != SHG_OK) return fail(st);
    printf("shgrain %s: c0 = %.6f (unit sphere: 3.544908), rebuilt volume %.4f\n", shg_version(), c[0], m.volume);
    shg_mesh_free(surface);
    shg_coeffs_free(coeffs);
    shg_fit_free(fit);
    shg_fit_options_free(opts);
    shg_mesh_free(mesh);
    return 0;
}
