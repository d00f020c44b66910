// Prints the tables as the C++ layer (cpp/include/shgrain.hpp) gives them to its hosts (the
// MeshLab filter builds its output values and parameter defaults from these calls), one
// tab-separated line each: `descriptor NAME UNIT`, `dem CODE NAME`, `default KEY VALUE`.
// Read by tests/ffi `hosts_list_the_library_tables`.
#include "shgrain.hpp"

#include <cstdio>

int main() {
    shg::require_abi();
    const std::vector<std::string> names = shg::descriptor_names(), units = shg::descriptor_units();
    for (std::size_t i = 0; i < names.size(); ++i) std::printf("descriptor\t%s\t%s\n", names[i].c_str(), units[i].c_str());
    const std::vector<std::string> dem = shg::dem_format_names();
    for (std::size_t i = 0; i < dem.size(); ++i) std::printf("dem\t%zu\t%s\n", i, dem[i].c_str());
    std::printf("default\tdescribe_oversampling\t%.17g\n", shg_describe_oversampling_default());
    std::printf("default\tfit_lmax\t%zu\n", shg_fit_lmax_default());
    std::printf("default\tfit_lmax_max\t%zu\n", shg_fit_lmax_max());
    // the sphere of radius 2 through Coeffs::descriptors() with its default oversampling, against
    // the same call with the library's default passed explicitly: equal only if the header's
    // default is the library's
    std::vector<double> v(9, 0.0);
    v[0] = 2.0 * 3.5449077018110318;  // sqrt(4 pi) R
    v[4] = 0.3;
    const shg::Coeffs c = shg::Coeffs(v, SHG_FRAME_INPUT);
    const std::vector<double> a = shg::descriptor_values(c.descriptors());
    const std::vector<double> b = shg::descriptor_values(c.descriptors(shg_describe_oversampling_default()));
    std::printf("default\tcoeffs_descriptors_is_library_default\t%d\n", a == b ? 1 : 0);
    return 0;
}
