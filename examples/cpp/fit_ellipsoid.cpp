// Fit SH coefficients through the C++ layer (cpp/include/shgrain.hpp) and print the
// principal frame and the energy spectrum.
// Build: c++ -std=c++17 -Iinclude -Icpp/include examples/cpp/fit_ellipsoid.cpp -Ltarget/release -lshgrain
#include "shgrain.hpp"

#include <cstdio>

int main() {
    try {
        shg::require_abi();
        shg::Mesh mesh = shg::Mesh::geodesic_sphere(16);
        mesh.transform({1, 0, 0, 0, 1.5, 0, 0, 0, 2}, {0, 0, 0});  // an ellipsoid 1 x 1.5 x 2
        shg::Fit fit = shg::fit(mesh, shg::FitOptions().lmax(8).lanczos(6));
        shg_frame f = fit.frame();
        std::printf("semi-axes %.3f %.3f %.3f\n", f.semi_axes[0], f.semi_axes[1], f.semi_axes[2]);
        std::vector<double> e = fit.coeffs().energy_spectrum();
        for (std::size_t l = 0; l < e.size(); l++) std::printf("E(%zu) = %.6f\n", l, e[l]);
    } catch (const shg::Error& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 1;
    }
    return 0;
}
