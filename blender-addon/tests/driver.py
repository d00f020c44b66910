# SPDX-License-Identifier: MIT OR Apache-2.0
"""Test driver run inside a Blender host by tests/blender/mod.rs.

    blender -b --factory-startup --python-exit-code 1 --python driver.py -- ARGS   (Blender 3.4)
    python driver.py ARGS                                                         (bpy module)

ARGS: ``--package PATH`` (the add-on zip: legacy zip or extension zip), ``--out FILE`` (JSON
results), ``--scenario NAME`` and scenario options ``--key value``. The add-on is installed the
way a user installs it (legacy: preferences.addon_install; extension:
extensions.package_install_files), enabled, then the scenario drives its operators. Any
failed check raises, so the host exits non-zero.
"""

import json
import os
import sys

import bpy

sys.dont_write_bytecode = True  # write nothing beside the sources


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    opts = {}
    key = None
    for a in argv:
        if a.startswith("--"):
            key = a[2:]
            opts[key] = True
        elif key is not None:
            opts[key] = a
            key = None
    return opts


def is_extension_host():
    return bpy.app.version >= (4, 2, 0)


def install(package):
    """Install and enable the add-on from ``package``; returns its module name."""
    if is_extension_host():
        repos = [r.module for r in bpy.context.preferences.extensions.repos]
        repo = "user_default" if "user_default" in repos else repos[0]
        result = bpy.ops.extensions.package_install_files(
            filepath=package, repo=repo, enable_on_install=True
        )
        assert result == {"FINISHED"}, "package_install_files returned {}".format(result)
        module = "bl_ext.{}.shgrain_blender".format(repo)
    else:
        result = bpy.ops.preferences.addon_install(filepath=package, overwrite=True)
        assert result == {"FINISHED"}, "addon_install returned {}".format(result)
        module = "shgrain_blender"
        result = bpy.ops.preferences.addon_enable(module=module)
        assert result == {"FINISHED"}, "addon_enable returned {}".format(result)
    assert module in bpy.context.preferences.addons, "{} is not enabled".format(module)
    return module


def addon_module(module):
    return sys.modules[module]


def main():
    opts = parse_args()
    if not is_extension_host():
        pass
    else:
        bpy.ops.wm.read_factory_settings(use_empty=False)
    module = install(opts["package"])
    mod = addon_module(module)
    native = sys.modules[module + "._native"]
    lib = native.loaded()
    results = {
        "blender": bpy.app.version_string,
        "module": module,
        "library_version": lib.version,
        "abi": lib.abi,
        "library_path": lib.path,
        "operators": sorted(
            name for name in ("shgrain_fit", "shgrain_fit_population",
                              "shgrain_generate_assembly", "shgrain_export_dem")
            if hasattr(bpy.ops.mesh, name)
        ),
    }
    scenario = opts.get("scenario", "install")
    import scenarios  # noqa: E402  (beside this file)

    results.update(getattr(scenarios, scenario)(mod, opts))
    with open(opts["out"], "w") as f:
        json.dump(results, f, indent=1, sort_keys=True)


sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
main()
