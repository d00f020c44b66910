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

/// Appends a mesh, shifted by `shift`, to a MeshLab mesh.
void appendToHost(CMeshO& cm, const shg::Mesh& m, const double shift[3])
{
	const std::vector<double> pos = m.positions();
	const std::vector<uint32_t> tri = m.triangles();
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

/// The representations the descriptors can be computed for with this C ABI. The SH-form
/// descriptors (and EI, FI, sphericity, convexity, inscribed sphere, roundness, curvatures)
/// come with the library's descriptor functions, which are not in the C ABI yet.
const char* const REPR_NAMES[] = {"mesh"};
const int N_REPR = 1;

typedef std::function<void(const std::string&, double)> Put;

int nonNegative(const RichParameterList& par, const char* name)
{
	const int v = par.getInt(name);
	if (v < 0)
		throw MLException(QString("shgrain: parameter %1 = %2 must be >= 0").arg(name).arg(v));
	return v;
}

/* ---- the library calls (C ABI through shgrain.hpp) ---------------------------------------- */

struct FitOptionsFree { void operator()(shg_fit_options* o) const { shg_fit_options_free(o); } };
struct FitFree { void operator()(shg_fit* f) const { shg_fit_free(f); } };

/// A fit of the current mesh: coefficients in its principal frame, the frame, ray statistics.
struct Fitted {
	shg::Coeffs coeffs{nullptr};
	shg_frame frame{};
	double multiFraction = 0, missFraction = 0;
};

/// The grain of a mesh as `shgrain fit` takes it: its outer closed shell, turned outward
/// (the library's triage with its default rules: cavities, fragments and slivers set aside).
shg::Mesh outerShell(const shg::Mesh& mesh)
{
	shg_mesh* m = nullptr;
	shg::check(shg_mesh_outer_shell(mesh.get(), nullptr, &m));
	return shg::Mesh(m);
}

/// Fits real SH up to `lmax` (Lanczos from `l0` when l0 > 0) to a closed outward shell with
/// the library's defaults otherwise: the same options as `shgrain fit` without flags.
Fitted fitMesh(const shg::Mesh& mesh, int lmax, int l0)
{
	shg_fit_options* o = nullptr;
	shg::check(shg_fit_options_new(&o));
	std::unique_ptr<shg_fit_options, FitOptionsFree> opts(o);
	shg::check(shg_fit_options_set_lmax(o, size_t(lmax)));
	if (l0 > 0)
		shg::check(shg_fit_options_set_lanczos(o, size_t(l0)));
	shg_fit* f = nullptr;
	shg::check(shg_fit_mesh(mesh.get(), o, &f));
	std::unique_ptr<shg_fit, FitFree> fit(f);
	Fitted out;
	shg_coeffs* c = nullptr;
	shg::check(shg_fit_coeffs(f, &c));
	out.coeffs = shg::Coeffs(c);
	shg::check(shg_fit_frame(f, &out.frame));
	out.multiFraction = shg_fit_multi_fraction(f);
	out.missFraction = shg_fit_miss_fraction(f);
	return out;
}

/// Coefficients from a NIST .anm file (any extension: the Thames sets use .dat).
shg::Coeffs readCoeffs(const std::string& path)
{
	shg_coeffs* c = nullptr;
	shg::check(shg_coeffs_read_anm(path.c_str(), &c));
	return shg::Coeffs(c);
}

/// Writes coefficients as NIST .anm text (the library writes atomically).
void writeCoeffs(const shg::Coeffs& c, const std::string& path)
{
	shg::check(shg_coeffs_write_anm(c.get(), path.c_str()));
}

/// The SH surface on a geodesic sphere of 20·res² triangles, in the coefficients' frame.
shg::Mesh reconstructMesh(const shg::Coeffs& c, int res)
{
	shg_mesh* m = nullptr;
	shg::check(shg_coeffs_reconstruct(c.get(), size_t(res), &m));
	return shg::Mesh(m);
}

/// Descriptors of the mesh (its outer shell), named as the columns of `shgrain describe`:
/// those the C ABI has today (exact mass properties and the principal frame).
std::vector<std::pair<std::string, double>> describeMesh(const shg::Mesh& mesh, const Fitted& f)
{
	std::vector<std::pair<std::string, double>> d;
	const shg::Measures m = mesh.measures();
	d.push_back({"volume", f.frame.volume});
	d.push_back({"area", m.area});
	d.push_back({"cx", f.frame.centroid[0]});
	d.push_back({"cy", f.frame.centroid[1]});
	d.push_back({"cz", f.frame.centroid[2]});
	d.push_back({"I1", f.frame.moments[0]});
	d.push_back({"I2", f.frame.moments[1]});
	d.push_back({"I3", f.frame.moments[2]});
	d.push_back({"a", f.frame.semi_axes[0]});
	d.push_back({"b", f.frame.semi_axes[1]});
	d.push_back({"c", f.frame.semi_axes[2]});
	return d;
}

/* ---- the filters, one function each -------------------------------------------------------- */

void fitDescribe(const RichParameterList& par, MeshDocument& md, const Put& put)
{
	const shg::Mesh mesh = outerShell(fromHost(currentMesh(md).cm));
	const int lmax = nonNegative(par, "lmax"), l0 = nonNegative(par, "lanczos_l0");
	const int repr = par.getEnum("representation");
	if (repr < 0 || repr >= N_REPR)
		throw MLException(QString("shgrain: representation %1 is not offered (0: mesh)").arg(repr));
	Fitted f = fitMesh(mesh, lmax, l0);
	put("lmax", lmax);
	put("n_coeffs", double(f.coeffs.size()));
	put("shell_faces", double(mesh.face_count()));
	put("multi_fraction", f.multiFraction);
	put("miss_fraction", f.missFraction);
	for (const auto& kv : describeMesh(mesh, f))
		put(std::string(REPR_NAMES[repr]) + "_" + kv.first, kv.second);
	const QString out = par.getString("coeffs_out");
	if (!out.isEmpty())
		writeCoeffs(f.coeffs, utf8(out));
}

void reconstruct(const RichParameterList& par, MeshDocument& md, const Put& put)
{
	const QString in = par.getString("coeffs_in");
	const int res = nonNegative(par, "resolution"), l0 = nonNegative(par, "lanczos_l0");
	Fitted f;
	if (in.isEmpty())
		f = fitMesh(outerShell(fromHost(currentMesh(md).cm)), nonNegative(par, "lmax"), 0);
	shg::Coeffs c = in.isEmpty() ? std::move(f.coeffs) : readCoeffs(utf8(in));
	if (l0 > 0)
		c = c.lanczos(size_t(l0));
	shg::Mesh m = reconstructMesh(c, res);
	if (in.isEmpty() && par.getBool("on_the_mesh")) {
		// Back from the principal frame onto the scan: p = R^T q + centroid.
		const double* r = f.frame.rotation;
		const std::array<double, 9> rt = {r[0], r[3], r[6], r[1], r[4], r[7], r[2], r[5], r[8]};
		m.transform(rt, {f.frame.centroid[0], f.frame.centroid[1], f.frame.centroid[2]});
	}
	const shg::Measures ms = m.measures();
	MeshModel* mm = newLayer(md, QString("SH reconstruction (lmax %1)").arg(c.lmax()));
	const double zero[3] = {0, 0, 0};
	appendToHost(mm->cm, m, zero);
	finishLayer(mm);
	put("lmax", double(c.lmax()));
	put("vertices", double(m.vertex_count()));
	put("faces", double(m.face_count()));
	put("volume", ms.volume);
	put("area", ms.area);
}

} // namespace

/* ---- names and help ---------------------------------------------------------------------- */

QString ShgrainFilters::filterNameOf(int id) const
{
	switch (id) {
	case SH_FIT_DESCRIBE: return "shgrain: SH Fit and Shape Descriptors";
	case SH_RECONSTRUCT: return "shgrain: SH Reconstruction";
	default: assert(0); return QString();
	}
}

QString ShgrainFilters::pythonNameOf(int id) const
{
	switch (id) {
	case SH_FIT_DESCRIBE: return "shgrain_sh_fit_and_descriptors";
	case SH_RECONSTRUCT: return "shgrain_sh_reconstruction";
	default: assert(0); return QString();
	}
}

QString ShgrainFilters::filterInfoOf(int id) const
{
	switch (id) {
	case SH_FIT_DESCRIBE:
		return "Fits real spherical harmonics r(theta, phi) up to degree lmax to the current mesh "
		       "(its outer closed shell, turned outward, in its principal frame; as <i>shgrain fit</i>) "
		       "and computes the mesh's shape descriptors under the column names of <i>shgrain "
		       "describe</i>: volume, area, centroid cx, cy, cz, principal inertias I1 &ge; I2 &ge; I3 "
		       "and the equivalent ellipsoid a &le; b &le; c. The values are logged and returned as the "
		       "filter's output values (keys mesh_&lt;descriptor&gt;, plus lmax, n_coeffs, shell_faces, "
		       "multi_fraction, miss_fraction); the coefficients can be written to an .anm file.";
	case SH_RECONSTRUCT:
		return "Creates a new layer with the SH surface reconstructed on a geodesic sphere of "
		       "20&middot;resolution&sup2; triangles, from a fit of the current mesh or from a "
		       "NIST .anm coefficient file, optionally "
		       "Lanczos-filtered from degree l0. The layer is in the coefficients' frame.";
	default: assert(0); return QString();
	}
}

std::vector<int> ShgrainFilters::available() const
{
	return {SH_FIT_DESCRIBE, SH_RECONSTRUCT};
}

bool ShgrainFilters::createsMeshWithoutInput(int id) const
{
	return id == SH_RECONSTRUCT;
}

/* ---- typed parameters -------------------------------------------------------------------- */

void ShgrainFilters::parametersFor(int id, const MeshModel*, RichParameterList& par) const
{
	switch (id) {
	case SH_FIT_DESCRIBE:
		par.addParam(RichInt("lmax", 20, "Max SH degree (lmax)", "Fit real SH of degrees 0..lmax ((lmax+1)^2 coefficients)."));
		par.addParam(RichInt("lanczos_l0", 0, "Lanczos l0 (0: none)", "When > 0, the fitted coefficients are Lanczos-filtered from degree l0 (thesis eq. 2.30)."));
		par.addParam(RichEnum("representation", 0, QStringList() << "mesh", "Representation",
			"Descriptors of the mesh itself (its outer shell). The SH form's descriptors need the library's descriptor functions in the C ABI."));
		par.addParam(RichString("coeffs_out", "", "Coefficient file (optional)",
			"When not empty, the fitted coefficients (principal frame) are written there as a NIST .anm file."));
		break;
	case SH_RECONSTRUCT:
		par.addParam(RichString("coeffs_in", "", "Coefficient file (empty: fit the current mesh)",
			"A NIST .anm coefficient file; when empty, the current mesh is fitted with lmax."));
		par.addParam(RichInt("lmax", 20, "Max SH degree of the fit", "Used only when fitting the current mesh."));
		par.addParam(RichInt("resolution", 20, "Resolution", "The geodesic sphere has 20*resolution^2 triangles."));
		par.addParam(RichInt("lanczos_l0", 0, "Lanczos l0 (0: none)", "When > 0, Lanczos-filter the coefficients from degree l0 before reconstruction."));
		par.addParam(RichBool("on_the_mesh", true, "Place on the mesh",
			"When fitting the current mesh: move the reconstruction from the principal frame back onto the mesh (world coordinates); otherwise it stays in the principal frame (centroid at the origin, a <= b <= c along x, y, z)."));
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
