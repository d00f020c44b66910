/* shgrain MeshLab filter plugin: the filters.
 *
 * Copyright (C) 2026 the shgrain authors. GPL-3.0-or-later (see LICENSE in this folder).
 *
 * Shaped like MeshLab's own filter_measure: an enum of filter ids (in shgrain_host.h),
 * filterName, pythonFilterName (the name pymeshlab shows), filterInfo, typed parameters and an
 * applyFilter (the host adapter's) that returns the measures in the output-values map and
 * throws MeshLab's exception (MLException) with the library's own message on error.
 *
 * All computing is done by libshgrain through its C ABI (include/shgrain.h); this file only
 * moves meshes between MeshLab's CMeshO and the ABI's flat arrays (positions double[3·nv],
 * triangles uint32[3·nf], counter-clockwise seen from outside) and names the results.
 */
#include "shgrain_host.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <memory>
#include <vector>

#include <vcg/complex/allocate.h>

#include <shgrain.hpp>

#if SHG_HOST == 2025
#define SHG_UPDATE_BOX_AND_NORMALS(mm) (mm)->updateBoxAndNormals()
#else
#define SHG_UPDATE_BOX_AND_NORMALS(mm) (mm)->UpdateBoxAndNormals()
#endif

namespace {

/* ---- MeshLab meshes <-> the C ABI's flat arrays (shgrain.hpp: RAII over shgrain.h) ------- */

/// The live (not deleted) vertices and faces of a MeshLab mesh as an ABI mesh.
shg::Mesh fromHost(const CMeshO& cm)
{
	std::vector<double> pos;
	std::vector<uint32_t> tri;
	std::vector<uint32_t> index(cm.vert.size(), 0);
	pos.reserve(3 * size_t(cm.vn));
	uint32_t n = 0;
	for (size_t i = 0; i < cm.vert.size(); ++i) {
		if (cm.vert[i].IsD())
			continue;
		index[i] = n++;
		for (int k = 0; k < 3; ++k)
			pos.push_back(double(cm.vert[i].cP()[k]));
	}
	tri.reserve(3 * size_t(cm.fn));
	for (const auto& f : cm.face) {
		if (f.IsD())
			continue;
		for (int k = 0; k < 3; ++k)
			tri.push_back(index[vcg::tri::Index(cm, f.cV(k))]);
	}
	return shg::Mesh(pos, tri);
}

/// Appends copies of `m` to a MeshLab mesh, one per placement (x, y, z, s in `placements`):
/// scaled by s, then moved by (x, y, z). A mesh as it is: {0, 0, 0, 1}; spheres of a clump:
/// the unit sphere at each (centre, radius).
void appendToHost(CMeshO& cm, const shg::Mesh& m, const std::vector<double>& placements)
{
	const std::vector<double> pos = m.positions();
	const std::vector<uint32_t> tri = m.triangles();
	const size_t nv = pos.size() / 3, nf = tri.size() / 3, n = placements.size() / 4;
	for (size_t s = 0; s < n; ++s) {
		const double* c = &placements[4 * s];
		const size_t v0 = cm.vert.size();
		auto vi = vcg::tri::Allocator<CMeshO>::AddVertices(cm, nv);
		for (size_t i = 0; i < nv; ++i, ++vi)
			vi->P() = Point3m(Scalarm(c[0] + c[3] * pos[3 * i]), Scalarm(c[1] + c[3] * pos[3 * i + 1]),
				Scalarm(c[2] + c[3] * pos[3 * i + 2]));
		auto fi = vcg::tri::Allocator<CMeshO>::AddFaces(cm, nf);
		for (size_t f = 0; f < nf; ++f, ++fi)
			for (int k = 0; k < 3; ++k)
				fi->V(k) = &cm.vert[v0 + tri[3 * f + k]];
	}
}

/// A new empty layer (made current, as MeshLab's own mesh-creation filters do).
MeshModel* newLayer(MeshDocument& md, const QString& label)
{
	return md.addNewMesh(QString(), label, true);
}

void finishLayer(MeshModel* mm) { SHG_UPDATE_BOX_AND_NORMALS(mm); }

const MeshModel& currentMesh(MeshDocument& md)
{
	if (md.mm() == nullptr || md.mm()->cm.fn == 0)
		throw MLException("shgrain: this filter needs a current mesh with faces");
	return *md.mm();
}

std::string utf8(const QString& s) { return s.toUtf8().toStdString(); }

/// The representations of the descriptors (`shgrain describe --repr`).
const QStringList REPR_NAMES = {"mesh", "sh", "both"};
enum { REPR_MESH, REPR_SH, REPR_BOTH };
const QStringList LAYOUT_NAMES = {"layers", "grid"};
enum { LAYOUT_LAYERS, LAYOUT_GRID };
const QStringList TARGET_NAMES = {"spheres", "max_volume_error", "max_surface_error"};
enum { TARGET_SPHERES, TARGET_VOLUME, TARGET_SURFACE };
/// The clump methods, in the order of `shgrain clump --method` (default first).
const QStringList METHOD_NAMES = {"coverage", "edt"};
const uint32_t METHOD_CODES[] = {SHG_CLUMP_COVERAGE, SHG_CLUMP_EDT};

typedef std::function<void(const std::string&, double)> Put;

int nonNegative(const RichParameterList& par, const char* name)
{
	const int v = par.getInt(name);
	if (v < 0)
		throw MLException(QString("shgrain: parameter %1 = %2 must be >= 0").arg(name).arg(v));
	return v;
}

int choice(const RichParameterList& par, const char* name, const QStringList& names)
{
	const int v = par.getEnum(name);
	if (v < 0 || v >= names.size())
		throw MLException(QString("shgrain: %1 = %2 is not one of %3").arg(name).arg(v).arg(names.join(", ")));
	return v;
}

/* ---- the library calls (C ABI through shgrain.hpp) ---------------------------------------- */

/// The grain of a host mesh as `shgrain fit` takes a file: its outer closed shell, turned
/// outward (the library's triage with its default rules: cavities, fragments, slivers aside).
shg::Mesh grainOf(MeshDocument& md) { return fromHost(currentMesh(md).cm).outer_shell(); }

/// Fits real SH up to `lmax` (Lanczos from `l0` when l0 > 0) with the library's defaults
/// otherwise: the same options as `shgrain fit` without flags.
shg::Fit fitMesh(const shg::Mesh& shell, int lmax, int l0)
{
	shg::FitOptions o;
	o.lmax(size_t(lmax));
	if (l0 > 0)
		o.lanczos(size_t(l0));
	return shg::fit(shell, o);
}

/// Descriptors under the column names of `shgrain describe`, in its CSV header order (both
/// from the library's table: shg::descriptor_names(), shg::descriptor_values()).
std::vector<std::pair<std::string, double>> describeColumns(const shg_descriptors& d)
{
	const std::vector<std::string> names = shg::descriptor_names();
	const std::vector<double> values = shg::descriptor_values(d);
	std::vector<std::pair<std::string, double>> out;
	for (size_t i = 0; i < names.size(); ++i)
		out.emplace_back(names[i], values[i]);
	return out;
}

/* ---- the filters, one function each -------------------------------------------------------- */

void fitDescribe(const RichParameterList& par, MeshDocument& md, const Put& put)
{
	const shg::Mesh mesh = grainOf(md);
	const int lmax = nonNegative(par, "lmax"), l0 = nonNegative(par, "lanczos_l0");
	const int repr = choice(par, "representation", REPR_NAMES);
	const double oversampling = par.getFloat("sh_oversampling");
	const shg::Fit f = fitMesh(mesh, lmax, l0);
	const shg::Coeffs c = f.coeffs();
	put("lmax", lmax);
	put("n_coeffs", double(c.size()));
	put("shell_faces", double(mesh.face_count()));
	put("multi_fraction", f.multi_fraction());
	put("miss_fraction", f.miss_fraction());
	if (repr != REPR_SH)
		for (const auto& kv : describeColumns(mesh.descriptors()))
			put(std::string("mesh_") + kv.first, kv.second);
	if (repr != REPR_MESH) {
		// As `shgrain describe --repr sh`: the SH form in its principal frame, the centroid and
		// the inscribed sphere's centre reported in the mesh's world coordinates.
		const shg_descriptors d = shg::to_world(f.frame(), c.descriptors(oversampling));
		for (const auto& kv : describeColumns(d))
			put(std::string("sh_") + kv.first, kv.second);
	}
	const QString out = par.getSaveFileName("coeffs_out");
	if (!out.isEmpty())
		c.write_anm(utf8(out));
}

void reconstruct(const RichParameterList& par, MeshDocument& md, const Put& put)
{
	const QString in = par.getOpenFileName("coeffs_in");
	const int res = nonNegative(par, "resolution"), l0 = nonNegative(par, "lanczos_l0");
	shg::Fit f{nullptr};
	if (in.isEmpty())
		f = fitMesh(grainOf(md), nonNegative(par, "lmax"), 0);
	shg::Coeffs c = in.isEmpty() ? f.coeffs() : shg::Coeffs::read_anm(utf8(in));
	if (l0 > 0)
		c = c.lanczos(size_t(l0));
	shg::Mesh m = c.reconstruct(size_t(res));
	if (in.isEmpty() && par.getBool("on_the_mesh")) {
		// Back from the principal frame onto the scan: p = R^T q + centroid.
		const shg_frame fr = f.frame();
		const double* r = fr.rotation;
		const std::array<double, 9> rt = {r[0], r[3], r[6], r[1], r[4], r[7], r[2], r[5], r[8]};
		m.transform(rt, {fr.centroid[0], fr.centroid[1], fr.centroid[2]});
	}
	const shg::Measures ms = m.measures();
	MeshModel* mm = newLayer(md, QString("SH reconstruction (lmax %1)").arg(c.lmax()));
	appendToHost(mm->cm, m, {0, 0, 0, 1});
	finishLayer(mm);
	put("lmax", double(c.lmax()));
	put("vertices", double(m.vertex_count()));
	put("faces", double(m.face_count()));
	put("volume", ms.volume);
	put("area", ms.area);
}

/// N grains drawn from a model file (as `shgrain sample -n N --seed S`), each reconstructed on a
/// geodesic sphere in its principal frame: one layer per grain, named as the sample's grains,
/// or one layer with the grains on a square grid in the xy plane (row-major, spacing 1.25 times
/// the largest grain's diameter about its origin).
void virtualGrains(const RichParameterList& par, MeshDocument& md, const Put& put)
{
	const int n = nonNegative(par, "n"), seed = nonNegative(par, "seed"), res = nonNegative(par, "resolution");
	const int layout = choice(par, "layout", LAYOUT_NAMES);
	const shg::Model model = shg::Model::read(utf8(par.getOpenFileName("model_file")));
	const shg::Population pop = model.sample(size_t(n), uint64_t(seed));
	std::vector<shg::Mesh> grains;
	double reach = 0, volume = 0;
	size_t vertices = 0, faces = 0;
	for (size_t i = 0; i < pop.size(); ++i) {
		grains.push_back(pop.coeffs(i).reconstruct(size_t(res)));
		const std::vector<double> p = grains.back().positions();
		for (size_t k = 0; k < p.size(); k += 3)
			reach = std::max(reach, std::sqrt(p[k] * p[k] + p[k + 1] * p[k + 1] + p[k + 2] * p[k + 2]));
		volume += grains.back().measures().volume;
		vertices += grains.back().vertex_count();
		faces += grains.back().face_count();
	}
	const double spacing = 2.5 * reach;
	const size_t cols = size_t(std::ceil(std::sqrt(double(pop.size()))));
	MeshModel* grid = layout == LAYOUT_GRID
		? newLayer(md, QString("virtual grains (%1, seed %2)").arg(n).arg(seed)) : nullptr;
	for (size_t i = 0; i < grains.size(); ++i) {
		if (grid) {
			appendToHost(grid->cm, grains[i], {spacing * double(i % cols), spacing * double(i / cols), 0, 1});
		} else {
			MeshModel* mm = newLayer(md, QString::fromStdString(pop.name(i)));
			appendToHost(mm->cm, grains[i], {0, 0, 0, 1});
			finishLayer(mm);
		}
	}
	if (grid)
		finishLayer(grid);
	put("grains", double(pop.size()));
	put("lmax", double(model.lmax()));
	put("vertices", double(vertices));
	put("faces", double(faces));
	put("volume", volume);
	if (grid)
		put("spacing", spacing);
}

/// The sphere clump of the current mesh's grain (as `shgrain clump` on the same file): a new
/// layer with each sphere as a geodesic sphere mesh in the mesh's coordinates, the clump file
/// (optional) and the quality numbers (`quality.csv`'s columns).
void sphereClump(const RichParameterList& par, MeshDocument& md, const Put& put)
{
	shg::ClumpOptions o;
	o.method(METHOD_CODES[choice(par, "method", METHOD_NAMES)]);
	switch (choice(par, "target", TARGET_NAMES)) {
	case TARGET_SPHERES: o.spheres(size_t(nonNegative(par, "spheres"))); break;
	case TARGET_VOLUME: o.max_volume_error(par.getFloat("max_error")); break;
	default: o.max_surface_error(par.getFloat("max_error")); break;
	}
	o.min_radius(par.getFloat("min_radius"));
	o.equal_radius(par.getBool("equal_radius"));
	o.voxels(size_t(nonNegative(par, "voxels")));
	o.max_spheres(size_t(nonNegative(par, "max_spheres")));
	const int res = nonNegative(par, "sphere_resolution");
	const shg::Mesh unit = shg::Mesh::geodesic_sphere(size_t(res));
	const shg::Clump clump(grainOf(md), o);
	const QString out = par.getSaveFileName("clump_out");
	if (!out.isEmpty())
		clump.write(utf8(out), par.getBool("clump_in_input_frame"));
	MeshModel* mm = newLayer(md, QString("sphere clump (%1 spheres)").arg(clump.sphere_count()));
	appendToHost(mm->cm, unit, clump.spheres(true));
	finishLayer(mm);
	const shg::ClumpQuality q = clump.quality();
	put("n_spheres", double(q.n_spheres));
	put("r_min", q.r_min);
	put("r_max", q.r_max);
	put("clump_volume", q.volume);
	put("volume_error", q.volume_error);
	put("com_offset", q.com_offset);
	put("inertia_error", q.inertia_error);
	put("surface_mean", q.surface_mean);
	put("surface_max", q.surface_max);
	put("volume_error_bound", q.volume_error_bound);
}

} // namespace

/* ---- names and help ---------------------------------------------------------------------- */

QString ShgrainFilters::filterNameOf(int id) const
{
	switch (id) {
	case SH_FIT_DESCRIBE: return "shgrain: SH Fit and Shape Descriptors";
	case SH_RECONSTRUCT: return "shgrain: SH Reconstruction";
	case VIRTUAL_GRAINS: return "shgrain: Virtual Grains";
	case SPHERE_CLUMP: return "shgrain: Sphere Clump";
	default: assert(0); return QString();
	}
}

QString ShgrainFilters::pythonNameOf(int id) const
{
	switch (id) {
	case SH_FIT_DESCRIBE: return "shgrain_sh_fit_and_descriptors";
	case SH_RECONSTRUCT: return "shgrain_sh_reconstruction";
	case VIRTUAL_GRAINS: return "shgrain_virtual_grains";
	case SPHERE_CLUMP: return "shgrain_sphere_clump";
	default: assert(0); return QString();
	}
}

QString ShgrainFilters::filterInfoOf(int id) const
{
	switch (id) {
	case SH_FIT_DESCRIBE:
		return "Fits real spherical harmonics r(theta, phi) up to degree lmax to the current mesh "
		       "(its outer closed shell, turned outward, in its principal frame; as <i>shgrain fit</i>) "
		       "and computes every shape descriptor of <i>shgrain describe</i> for the mesh, the SH "
		       "form or both: volume, area, centroid, principal inertias, equivalent ellipsoid, EI, FI, "
		       "sphericity, convexity, inscribed sphere, roundness, mean curvatures, Gauss-Bonnet, "
		       "hull volume, corner fraction. The values are logged and returned as the filter's output "
		       "values (keys mesh_&lt;column&gt; and sh_&lt;column&gt;, plus lmax, n_coeffs, shell_faces, "
		       "multi_fraction, miss_fraction); the coefficients can be written to an .anm file.";
	case SH_RECONSTRUCT:
		return "Creates a new layer with the SH surface reconstructed on a geodesic sphere of "
		       "20&middot;resolution&sup2; triangles, from a fit of the current mesh or from a "
		       "NIST .anm coefficient file, optionally "
		       "Lanczos-filtered from degree l0. A fit of the current mesh is placed back on the mesh "
		       "(its world coordinates) while <i>Place on the mesh</i> is on (the default); without it, "
		       "and for a coefficient file, the layer is in the coefficients' frame (for a fit the "
		       "principal frame: centroid at the origin, a &le; b &le; c along x, y, z).";
	case VIRTUAL_GRAINS:
		return "Draws N virtual grains from a model file written by <i>shgrain model fit</i> with a "
		       "seed (exactly <i>shgrain sample -n N --seed S</i>) and reconstructs each on a geodesic "
		       "sphere of 20&middot;resolution&sup2; triangles, in its principal frame: one layer per "
		       "grain (virtual_0, virtual_1, ...) or one layer with the grains on a square grid.";
	case SPHERE_CLUMP:
		return "Builds the sphere clump of the current mesh (its outer closed shell; exactly "
		       "<i>shgrain clump</i>) for a number of spheres or an error target, and creates a layer "
		       "with each sphere as a geodesic sphere mesh in the mesh's coordinates. The quality numbers "
		       "(those of quality.csv) are logged and returned as output values; the clump file "
		       "(x y z r per sphere) can be written.";
	default: assert(0); return QString();
	}
}

std::vector<int> ShgrainFilters::available() const
{
	return {SH_FIT_DESCRIBE, SH_RECONSTRUCT, VIRTUAL_GRAINS, SPHERE_CLUMP};
}

bool ShgrainFilters::createsMeshWithoutInput(int id) const
{
	return id == SH_RECONSTRUCT || id == VIRTUAL_GRAINS;
}

/* ---- typed parameters -------------------------------------------------------------------- */

void ShgrainFilters::parametersFor(int id, const MeshModel*, RichParameterList& par) const
{
	switch (id) {
	case SH_FIT_DESCRIBE:
		par.addParam(RichInt("lmax", int(shg_fit_lmax_default()), "Max SH degree (lmax)", "Fit real SH of degrees 0..lmax ((lmax+1)^2 coefficients)."));
		par.addParam(RichInt("lanczos_l0", 0, "Lanczos l0 (0: none)", "When > 0, the fitted coefficients are Lanczos-filtered from degree l0 (thesis eq. 2.30)."));
		par.addParam(RichEnum("representation", REPR_MESH, REPR_NAMES, "Representation",
			"Descriptors of the mesh itself (its outer shell), of the fitted SH form, or both (shgrain describe --repr)."));
		par.addParam(RichFloat("sh_oversampling", shg_describe_oversampling_default(), "SH grid oversampling",
			"Grid oversampling (>= 1) of the SH form's area and curvature integrals (shgrain describe --oversampling)."));
		par.addParam(ShgSaveFile("coeffs_out", "", "*.anm", "Coefficient file (optional)",
			"When not empty, the fitted coefficients (principal frame) are written there as a NIST .anm file."));
		break;
	case SH_RECONSTRUCT:
		par.addParam(ShgOpenFile("coeffs_in", "", QStringList{"*.anm"}, "Coefficient file (empty: fit the current mesh)",
			"A NIST .anm coefficient file; when empty, the current mesh is fitted with lmax."));
		par.addParam(RichInt("lmax", int(shg_fit_lmax_default()), "Max SH degree of the fit", "Used only when fitting the current mesh."));
		par.addParam(RichInt("resolution", 20, "Resolution", "The geodesic sphere has 20*resolution^2 triangles."));
		par.addParam(RichInt("lanczos_l0", 0, "Lanczos l0 (0: none)", "When > 0, Lanczos-filter the coefficients from degree l0 before reconstruction."));
		par.addParam(RichBool("on_the_mesh", true, "Place on the mesh",
			"When fitting the current mesh: move the reconstruction from the principal frame back onto the mesh (world coordinates); otherwise it stays in the principal frame (centroid at the origin, a <= b <= c along x, y, z)."));
		break;
	case VIRTUAL_GRAINS:
		par.addParam(ShgOpenFile("model_file", "", QStringList{"*.json"}, "Model file", "A model file written by shgrain model fit (JSON)."));
		par.addParam(RichInt("n", 4, "Number of grains", "How many virtual grains to draw (shgrain sample -n)."));
		par.addParam(RichInt("seed", 0, "Seed", "Grain i draws from ChaCha8(seed, stream i): the same seed gives the same grains (shgrain sample --seed)."));
		par.addParam(RichInt("resolution", 20, "Resolution", "Each grain's geodesic sphere has 20*resolution^2 triangles."));
		par.addParam(RichEnum("layout", LAYOUT_LAYERS, LAYOUT_NAMES, "Layout",
			"One layer per grain, or one layer with the grains on a square grid in the xy plane."));
		break;
	case SPHERE_CLUMP:
		par.addParam(RichEnum("target", TARGET_SPHERES, TARGET_NAMES, "Target",
			"A number of spheres, or add spheres until the relative volume error or the mean surface deviation / R_eq is at most max_error (shgrain clump --spheres / --max-volume-error / --max-surface-error)."));
		par.addParam(RichInt("spheres", 20, "Spheres", "Number of spheres for the target 'spheres'."));
		par.addParam(RichFloat("max_error", 0.05f, "Error target", "The error bound of the targets max_volume_error and max_surface_error."));
		par.addParam(RichEnum("method", 0, METHOD_NAMES, "Method",
			"Centre selection: greedy set cover of the uncovered volume (coverage) or the deepest uncovered point (edt)."));
		par.addParam(RichFloat("min_radius", 0, "Smallest radius", "Smallest sphere radius, in the mesh's length unit."));
		par.addParam(RichBool("equal_radius", false, "Equal radii", "All spheres of one radius."));
		par.addParam(RichInt("voxels", 48, "Voxels", "Voxels along the grain's longest side (8..1024)."));
		par.addParam(RichInt("max_spheres", 1000, "Most spheres", "Most spheres an error target may use."));
		par.addParam(RichInt("sphere_resolution", 4, "Sphere mesh resolution", "Each sphere of the layer is a geodesic sphere of 20*resolution^2 triangles."));
		par.addParam(ShgSaveFile("clump_out", "", "*.txt", "Clump file (optional)",
			"When not empty, the clump file (x y z r per sphere, as shgrain clump writes it) is written there."));
		par.addParam(RichBool("clump_in_input_frame", false, "File in the mesh's coordinates",
			"Write the clump file in the mesh's coordinates (shgrain clump --input-frame) instead of the principal frame with the clump's centre of mass at the origin."));
		break;
	default: assert(0);
	}
}

/* ---- dispatch: library errors become MLException ------------------------------------------ */

ShgValues ShgrainFilters::run(int id, const RichParameterList& par, MeshDocument& md)
{
	ShgValues out;
	const Put put = [&](const std::string& k, double v) {
		out.push_back({k, QVariant(v)});
		say(QString("%1 = %2").arg(QString::fromStdString(k)).arg(v, 0, 'g', 17));
	};
	try {
		shg::require_abi();
		switch (id) {
		case SH_FIT_DESCRIBE: fitDescribe(par, md, put); break;
		case SH_RECONSTRUCT: reconstruct(par, md, put); break;
		case VIRTUAL_GRAINS: virtualGrains(par, md, put); break;
		case SPHERE_CLUMP: sphereClump(par, md, put); break;
		default: throw MLException(QString("shgrain: filter id %1 is not offered by this build").arg(id));
		}
	} catch (const MLException&) {
		throw;
	} catch (const shg::Error& e) {
		// The library's own message ("SHG_ERR_PARSE: file x.csv, line 3: ...").
		throw MLException(QString("shgrain: %1").arg(QString::fromUtf8(e.what())));
	} catch (const std::exception& e) {
		throw MLException(QString("shgrain: %1").arg(QString::fromUtf8(e.what())));
	}
	return out;
}
