/* shgrain MeshLab filter plugin: the host adapter.
 *
 * Copyright (C) 2026 the shgrain authors. GPL-3.0-or-later (see LICENSE in this folder):
 * this plugin links MeshLab and vcglib; the shgrain library itself is reached only through
 * its C ABI (include/shgrain.h).
 *
 * One filter source (filter_shgrain.cpp) serves two MeshLab plugin interfaces. This header is
 * the only place where they differ:
 *
 *   SHG_HOST == 2025 : MeshLab 2025.07 as shipped in pymeshlab 2025.7.post1. Interface
 *                      FilterPlugin (IID vcg.meshlab.FilterPlugin/1.0), double precision
 *                      (-DMESHLAB_SCALAR=double). applyFilter returns the output-values map
 *                      (pymeshlab hands it back as a dict) and throws MLException on error.
 *   SHG_HOST == 2020 : desktop MeshLab 2020.09 (Debian bookworm), interface
 *                      MeshFilterInterface (IID vcg.meshlab.MeshFilterInterface/1.0), float.
 *                      applyFilter returns a bool: the values go to the log and, when the
 *                      "json_out" parameter names a file, to a JSON object in that file; an
 *                      error sets errorMessage and returns false (meshlabserver exits 255).
 *
 * The filters themselves are written once against host-neutral hooks (available, filterNameOf,
 * pythonNameOf, filterInfoOf, parametersFor, run) and the output-values map.
 */
#ifndef SHGRAIN_HOST_H
#define SHGRAIN_HOST_H

#include <map>
#include <string>
#include <vector>

#include <QObject>
#include <QString>
#include <QVariant>

#if SHG_HOST == 2025
#include <common/plugins/interfaces/filter_plugin.h>
#include <common/mlexception.h>
#elif SHG_HOST == 2020
#include <common/interfaces.h>
#include <common/mlexception.h>
#else
#error "define SHG_HOST as 2025 (pymeshlab 2025.07) or 2020 (desktop MeshLab 2020.09)"
#endif

/// File parameters (a file picker in MeshLab's filter dialog; a path string in pymeshlab and
/// in .mlx scripts): RichFileOpen / RichFileSave in 2025.07, RichOpenFile / RichSaveFile in
/// 2020.09, with the same constructor (name, default, extensions, label, help). Read with
/// getOpenFileName / getSaveFileName in both.
#if SHG_HOST == 2025
typedef RichFileOpen ShgOpenFile;
typedef RichFileSave ShgSaveFile;
#else
typedef RichOpenFile ShgOpenFile;
typedef RichSaveFile ShgSaveFile;
#endif

/// Output values of one filter run, in the order they were produced (name, value).
typedef std::vector<std::pair<std::string, QVariant>> ShgValues;

/// Host-neutral part, implemented once in filter_shgrain.cpp.
class ShgrainFilters
{
public:
	enum {
		SH_FIT_DESCRIBE,   ///< measure: SH fit of the current mesh + every descriptor
		SH_RECONSTRUCT,    ///< new layer: SH reconstruction (current mesh's fit or a file)
		VIRTUAL_GRAINS,    ///< new layers: grains sampled from a model file with a seed
		SPHERE_CLUMP       ///< new layer: the current mesh's sphere clump (+ clump file)
	};
	virtual ~ShgrainFilters() {}

	/// The filters this build offers (those whose library functions the C ABI has).
	std::vector<int> available() const;
	QString filterNameOf(int id) const;
	QString pythonNameOf(int id) const;
	QString filterInfoOf(int id) const;
	bool createsMeshWithoutInput(int id) const;
	/// Typed parameters of filter `id`; `current` is the current mesh or null.
	void parametersFor(int id, const MeshModel* current, RichParameterList& par) const;
	/// Runs filter `id`; throws MLException with the library's message on any error.
	ShgValues run(int id, const RichParameterList& par, MeshDocument& md);

protected:
	/// Writes one line to the host's log.
	virtual void say(const QString& line) = 0;
};

#if SHG_HOST == 2025

class ShgrainFilterPlugin : public QObject, public FilterPlugin, public ShgrainFilters
{
	Q_OBJECT
	MESHLAB_PLUGIN_IID_EXPORTER(FILTER_PLUGIN_IID)
	Q_INTERFACES(FilterPlugin)

public:
	ShgrainFilterPlugin()
	{
		for (int id : available())
			typeList.push_back(id);
		for (ActionIDType tt : types())
			actionList.push_back(new QAction(filterName(tt), this));
	}
	QString pluginName() const override { return "FilterShgrain"; }
	QString filterName(ActionIDType f) const override { return filterNameOf(f); }
	QString pythonFilterName(ActionIDType f) const override { return pythonNameOf(f); }
	QString filterInfo(ActionIDType f) const override { return filterInfoOf(f); }
	FilterClass getClass(const QAction* a) const override
	{
		return ID(a) == SH_FIT_DESCRIBE ? FilterPlugin::Measure : FilterPlugin::MeshCreation;
	}
	FilterArity filterArity(const QAction* a) const override
	{
		return createsMeshWithoutInput(ID(a)) ? NONE : SINGLE_MESH;
	}
	int postCondition(const QAction*) const override { return MeshModel::MM_NONE; }
	RichParameterList initParameterList(const QAction* a, const MeshDocument& md) override
	{
		RichParameterList par;
		parametersFor(ID(a), md.mm(), par);
		return par;
	}
	std::map<std::string, QVariant> applyFilter(
		const QAction* a, const RichParameterList& par, MeshDocument& md,
		unsigned int& postConditionMask, vcg::CallBackPos*) override
	{
		postConditionMask = MeshModel::MM_NONE;
		std::map<std::string, QVariant> out;
		for (auto& kv : run(ID(a), par, md))
			out[kv.first] = kv.second;
		return out;
	}

protected:
	void say(const QString& line) override { log("%s", qUtf8Printable(line)); }
};

#else /* SHG_HOST == 2020 */

class ShgrainFilterPlugin : public QObject, public MeshFilterInterface, public ShgrainFilters
{
	Q_OBJECT
	MESHLAB_PLUGIN_IID_EXPORTER(MESH_FILTER_INTERFACE_IID)
	Q_INTERFACES(MeshFilterInterface)

public:
	ShgrainFilterPlugin()
	{
		for (int id : available())
			typeList << id;
		for (FilterIDType tt : types())
			actionList << new QAction(filterName(tt), this);
	}
	QString pluginName() const override { return "FilterShgrain"; }
	QString filterName(FilterIDType f) const override { return filterNameOf(f); }
	QString filterInfo(FilterIDType f) const override { return filterInfoOf(f); }
	FilterClass getClass(QAction* a) override
	{
		return ID(a) == SH_FIT_DESCRIBE ? MeshFilterInterface::Measure
		                                : MeshFilterInterface::MeshCreation;
	}
	FILTER_ARITY filterArity(QAction* a) const override
	{
		return createsMeshWithoutInput(ID(a)) ? NONE : SINGLE_MESH;
	}
	int postCondition(QAction*) const override { return MeshModel::MM_NONE; }
	void initParameterSet(QAction* a, MeshDocument& md, RichParameterList& par) override
	{
		parametersFor(ID(a), md.mm(), par);
		par.addParam(ShgSaveFile("json_out", "", "*.json", "JSON output file",
			"MeshLab 2020.09 filters return no values: when not empty, the filter's output "
			"values are written to this file as one JSON object (they are also logged)."));
	}
	bool applyFilter(QAction* a, MeshDocument& md, const RichParameterList& par,
		vcg::CallBackPos*) override;

protected:
	void say(const QString& line) override { Log("%s", qUtf8Printable(line)); }
};

#endif

#endif
