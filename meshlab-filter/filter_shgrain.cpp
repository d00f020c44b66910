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

#include <cmath>
#include <memory>
#include <vector>

#include <vcg/complex/allocate.h>

#include <shgrain.h>

#if SHG_HOST == 2025
#define SHG_UPDATE_BOX_AND_NORMALS(mm) (mm)->updateBoxAndNormals()
#else
#define SHG_UPDATE_BOX_AND_NORMALS(mm) (mm)->UpdateBoxAndNormals()
#endif

namespace {

/* ---- the C ABI, seen from C++: status -> MLException, handles -> unique_ptr ---------- */

/// Throws MLException("shgrain: <what>: <the library's last error>") unless `s` is SHG_OK.
void check(shg_status s, const char* what)
{
	if (s == SHG_OK)
		return;
	std::vector<char> buf(shg_last_error(nullptr, 0) + 1, '\0');
	shg_last_error(buf.data(), buf.size());
	QString msg = QString::fromUtf8(buf.data());
	if (msg.isEmpty())
		msg = shg_status_name(s);
	throw MLException(QString("shgrain: %1: %2").arg(what, msg));
}

struct MeshFree { void operator()(shg_mesh* m) const { shg_mesh_free(m); } };
struct CoeffsFree { void operator()(shg_coeffs* c) const { shg_coeffs_free(c); } };
typedef std::unique_ptr<shg_mesh, MeshFree> Mesh;
typedef std::unique_ptr<shg_coeffs, CoeffsFree> Coeffs;

std::string utf8(const QString& s) { return s.toUtf8().toStdString(); }

/// The live (not deleted) vertices and faces of a MeshLab mesh as an ABI mesh.
Mesh fromHost(const CMeshO& cm)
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
	shg_mesh* m = nullptr;
	check(shg_mesh_new(pos.data(), pos.size() / 3, tri.data(), tri.size() / 3, &m), "reading the current mesh");
	return Mesh(m);
}

/// Flat copies of an ABI mesh.
void flat(const shg_mesh* m, std::vector<double>& pos, std::vector<uint32_t>& tri)
{
	pos.assign(3 * shg_mesh_vertex_count(m), 0.0);
	tri.assign(3 * shg_mesh_face_count(m), 0u);
	check(shg_mesh_copy_positions(m, pos.data(), pos.size()), "copying positions");
	check(shg_mesh_copy_triangles(m, tri.data(), tri.size()), "copying triangles");
}

/// Appends `pos`/`tri` (offset by `shift`) to a MeshLab mesh.
void appendToHost(CMeshO& cm, const std::vector<double>& pos, const std::vector<uint32_t>& tri,
	const double shift[3])
{
	const size_t v0 = cm.vert.size();
	const size_t nv = pos.size() / 3, nf = tri.size() / 3;
	auto vi = vcg::tri::Allocator<CMeshO>::AddVertices(cm, nv);
	for (size_t i = 0; i < nv; ++i, ++vi)
		vi->P() = Point3m(Scalarm(pos[3 * i] + shift[0]), Scalarm(pos[3 * i + 1] + shift[1]),
			Scalarm(pos[3 * i + 2] + shift[2]));
	auto fi = vcg::tri::Allocator<CMeshO>::AddFaces(cm, nf);
	for (size_t f = 0; f < nf; ++f, ++fi)
		for (int k = 0; k < 3; ++k)
			fi->V(k) = &cm.vert[v0 + tri[3 * f + k]];
}

/// A new layer holding `m`.
MeshModel* newLayer(MeshDocument& md, const QString& label, const shg_mesh* m)
{
	std::vector<double> pos;
	std::vector<uint32_t> tri;
	flat(m, pos, tri);
	MeshModel* mm = md.addNewMesh(QString(), label, false);
	const double zero[3] = {0, 0, 0};
	appendToHost(mm->cm, pos, tri, zero);
	SHG_UPDATE_BOX_AND_NORMALS(mm);
	return mm;
}

const MeshModel& current(MeshDocument& md)
{
	if (md.mm() == nullptr || md.mm()->cm.fn == 0)
		throw MLException("shgrain: this filter needs a current mesh with faces");
	return *md.mm();
}

const char* const REPR_NAMES[] = {"mesh", "sh", "both"};

} // namespace

/* ---- names and help ---------------------------------------------------------------------- */

QString ShgrainFilters::filterNameOf(int id) const
{
	switch (id) {
	case SH_FIT_DESCRIBE: return "shgrain: SH Fit and Shape Descriptors";
	case SH_RECONSTRUCT: return "shgrain: SH Reconstruction";
	case VIRTUAL_GRAINS: return "shgrain: Virtual Grains from a Model";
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
		       "(its outer shell, in its principal frame) and computes every shape descriptor of "
		       "<i>shgrain describe</i> (volume, area, centroid, principal inertias, equivalent "
		       "ellipsoid a &le; b &le; c, EI, FI, sphericity, convexity, inscribed sphere, roundness, "
		       "mean curvatures, Gauss-Bonnet check) for the mesh, the SH form or both. The values "
		       "are logged and returned as the filter's output values (keys "
		       "&lt;representation&gt;_&lt;descriptor&gt;); the coefficients can be written to a file.";
	case SH_RECONSTRUCT:
		return "Creates a new layer with the SH surface reconstructed on a geodesic sphere of "
		       "20&middot;resolution&sup2; triangles, from a fit of the current mesh or from a "
		       "coefficient file (.anm, or shgrain's CSV with its JSON sidecar), optionally "
		       "Lanczos-filtered from degree l0. The layer is in the coefficients' frame.";
	case VIRTUAL_GRAINS:
		return "Samples N virtual grains from a shgrain model file with a seed (same seed, same "
		       "grains) and creates them as N layers or as one layer laid out on a grid.";
	case SPHERE_CLUMP:
		return "Builds a clump of overlapping spheres approximating the current mesh, creates a "
		       "layer showing the spheres and writes the clump file with its quality numbers.";
	default: assert(0); return QString();
	}
}

bool ShgrainFilters::createsMeshWithoutInput(int id) const
{
	return id == VIRTUAL_GRAINS || id == SH_RECONSTRUCT;
}

/* ---- typed parameters -------------------------------------------------------------------- */

void ShgrainFilters::parametersFor(int id, const MeshModel*, RichParameterList& par) const
{
	switch (id) {
	case SH_FIT_DESCRIBE:
		par.addParam(RichInt("lmax", 20, "Max SH degree (lmax)", "Fit real SH of degrees 0..lmax ((lmax+1)^2 coefficients)."));
		par.addParam(RichInt("lanczos_l0", 0, "Lanczos l0 (0: none)", "When > 0, the fitted coefficients are Lanczos-filtered from degree l0 (thesis eq. 2.30)."));
		par.addParam(RichEnum("representation", 2, QStringList() << "mesh" << "sh" << "both", "Representation",
			"Descriptors of the mesh itself, of the fitted SH form, or of both."));
		par.addParam(RichString("coeffs_out", "", "Coefficient file (optional)",
			"When not empty, the coefficients are written there: .anm (NIST format) or .csv (with a JSON sidecar of the conventions)."));
		break;
	case SH_RECONSTRUCT:
		par.addParam(RichString("coeffs_in", "", "Coefficient file (empty: fit the current mesh)",
			"An .anm file or shgrain's coefficient CSV; when empty, the current mesh is fitted with lmax."));
		par.addParam(RichInt("lmax", 20, "Max SH degree of the fit", "Used only when fitting the current mesh."));
		par.addParam(RichInt("resolution", 20, "Resolution", "The geodesic sphere has 20*resolution^2 triangles."));
		par.addParam(RichInt("lanczos_l0", 0, "Lanczos l0 (0: none)", "When > 0, Lanczos-filter the coefficients from degree l0 before reconstruction."));
		break;
	case VIRTUAL_GRAINS:
		par.addParam(RichString("model", "", "Model file", "A model file written by shgrain fit-model."));
		par.addParam(RichInt("count", 4, "Number of grains", "How many grains to sample."));
		par.addParam(RichInt("seed", 1, "Seed", "Random seed: the same seed gives the same grains."));
		par.addParam(RichInt("resolution", 12, "Resolution", "Each grain has 20*resolution^2 triangles."));
		par.addParam(RichBool("grid", false, "One layer on a grid", "When checked, all grains go into one layer, laid out on a square grid; otherwise one layer per grain."));
		break;
	case SPHERE_CLUMP:
		par.addParam(RichInt("spheres", 20, "Number of spheres", "Upper bound on the spheres of the clump."));
		par.addParam(RichString("clump_out", "", "Clump file", "Where to write the clump (spheres and quality numbers); empty: not written."));
		break;
	default: assert(0);
	}
}

/* ---- the filters ------------------------------------------------------------------------- */

ShgValues ShgrainFilters::run(int id, const RichParameterList& par, MeshDocument& md)
{
	ShgValues out;
	auto put = [&](const std::string& k, double v) {
		out.push_back({k, QVariant(v)});
		say(QString("%1 = %2").arg(QString::fromStdString(k)).arg(v, 0, 'g', 17));
	};
	(void)put;
	(void)par;
	(void)md;
	switch (id) {
	default:
		throw MLException(QString("shgrain: filter %1 is not available in this build").arg(filterNameOf(id)));
	}
	return out;
}
