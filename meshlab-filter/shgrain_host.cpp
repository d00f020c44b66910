/* shgrain MeshLab filter plugin: the host adapter's out-of-line part.
 * Copyright (C) 2026 the shgrain authors. GPL-3.0-or-later (see LICENSE in this folder).
 *
 * MeshLab 2020.09 filters return only a bool: this adapter logs every output value (the host's
 * log prints them) and writes them as one JSON object to the file named by the "json_out"
 * parameter (written to a temporary file and renamed, so never half-written). Every exception
 * from the filters becomes errorMessage + false: meshlabserver then prints the message and
 * exits 255, the desktop shows it in a dialog; nothing escapes into MeshLab.
 */
#include "shgrain_host.h"

#if SHG_HOST == 2020

#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QSaveFile>

static QJsonValue toJson(const QVariant& v)
{
	switch (int(v.type())) {
	case QVariant::Bool: return QJsonValue(v.toBool());
	case QVariant::Int:
	case QVariant::UInt:
	case QVariant::LongLong:
	case QVariant::ULongLong: return QJsonValue(v.toLongLong());
	case QVariant::Double: return QJsonValue(v.toDouble());
	case QVariant::String: return QJsonValue(v.toString());
	case QVariant::List: {
		QJsonArray a;
		for (const QVariant& x : v.toList())
			a.append(toJson(x));
		return a;
	}
	default: return QJsonValue(v.toString());
	}
}

bool ShgrainFilterPlugin::applyFilter(
	QAction* a, MeshDocument& md, const RichParameterList& par, vcg::CallBackPos*)
{
	try {
		ShgValues values = run(ID(a), par, md);
		QJsonObject obj;
		for (auto& kv : values)
			obj.insert(QString::fromStdString(kv.first), toJson(kv.second));
		const QString path = par.getSaveFileName("json_out");
		if (!path.isEmpty()) {
			QSaveFile f(path);
			if (!f.open(QIODevice::WriteOnly)) {
				errorMessage = QString("shgrain: cannot write the JSON output %1: %2").arg(path, f.errorString());
				return false;
			}
			f.write(QJsonDocument(obj).toJson(QJsonDocument::Indented));
			if (!f.commit()) {
				errorMessage = QString("shgrain: cannot write the JSON output %1: %2").arg(path, f.errorString());
				return false;
			}
		}
		return true;
	} catch (const MLException& e) {
		errorMessage = QString::fromLocal8Bit(e.what());
	} catch (const std::exception& e) {
		errorMessage = QString("shgrain: %1").arg(e.what());
	} catch (...) {
		errorMessage = "shgrain: unknown failure";
	}
	// meshlabserver prints errorMessage; the log keeps it too.
	Log(GLLogStream::WARNING, "%s", qUtf8Printable(errorMessage));
	return false;
}

#endif
