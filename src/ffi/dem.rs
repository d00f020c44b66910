//! DEM export (`shgrain export-dem`): `shg_dem_options` (every option of the command, plus
//! grains already placed by the host) and the two exports, from clump handles or from a
//! clump folder written by `shgrain clump`.

use super::clump::{clump_ref, shg_clump};
use super::{arg, guard, guard_value, mul, out, path_arg, put, shg_status, slice, FfiResult};
use crate::dem::{Format, Placed, SetupOptions, Template};
use crate::Error;
use std::ffi::c_char;

/// DEM format code: LIGGGHTS (`in.liggghts` + `templates/<name>.txt`).
pub const SHG_DEM_LIGGGHTS: u32 = 0;
/// DEM format code: YADE (`yade_run.py`).
pub const SHG_DEM_YADE: u32 = 1;
/// DEM format code: LAMMPS (`in.lammps` + `templates/<name>.mol`).
pub const SHG_DEM_LAMMPS: u32 = 2;
/// DEM format code: Itasca PFC 3D (`pfc_run.p3dat`; not verified by a run).
pub const SHG_DEM_PFC: u32 = 3;
/// DEM format code: MercuryDPM (`templates/<name>.clump` + `mercury_assembly.txt`; not verified).
pub const SHG_DEM_MERCURYDPM: u32 = 4;

/// Options of a DEM export. Defaults as `shgrain export-dem`: LIGGGHTS, density 2650 kg/m³,
/// one grain per template, a box sized at solid fraction 0.5, seed 0, a cap of 2,000,000
/// steps, settled at 1e-3 of the peak kinetic energy, Young's modulus 5e7 Pa, Poisson's ratio
/// 0.3, friction 0.5, restitution 0.5, no rolling resistance, unknown length unit (metres),
/// mass and inertia given explicitly, grains placed by the draw.
pub struct shg_dem_options {
    pub(crate) format: Format,
    pub(crate) setup: SetupOptions,
}

fn opts_mut<'a>(o: *mut shg_dem_options) -> FfiResult<&'a mut shg_dem_options> {
    out(o, "options")
}

fn positive(v: f64, what: &str) -> FfiResult<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(Error::Param(format!("{what} {v} must be positive and finite")).into())
    }
}

/// Default options (see `shg_dem_options`).
#[no_mangle]
pub extern "C" fn shg_dem_options_new(out_options: *mut *mut shg_dem_options) -> shg_status {
    guard(|| {
        put(out(out_options, "out_options")?, shg_dem_options { format: Format::Liggghts, setup: SetupOptions::default() });
        Ok(())
    })
}

/// Releases options; NULL does nothing.
#[no_mangle]
pub extern "C" fn shg_dem_options_free(options: *mut shg_dem_options) {
    guard_value((), || super::drop_handle(options))
}

/// The DEM code (`SHG_DEM_*`; `--format`).
#[no_mangle]
pub extern "C" fn shg_dem_options_set_format(options: *mut shg_dem_options, format: u32) -> shg_status {
    guard(|| {
        let o = opts_mut(options)?;
        o.format = *Format::ALL
            .get(format as usize)
            .ok_or_else(|| Error::Param(format!("DEM format code {format} is not one of SHG_DEM_* (0..=4)")))?;
        Ok(())
    })
}

/// Grain density (kg/m³; `--density`).
#[no_mangle]
pub extern "C" fn shg_dem_options_set_density(options: *mut shg_dem_options, density: f64) -> shg_status {
    guard(|| {
        let o = opts_mut(options)?;
        o.setup.density = positive(density, "density")?;
        Ok(())
    })
}

/// Number of grains in the assembly (`--assembly N`; 0 = one per template).
#[no_mangle]
pub extern "C" fn shg_dem_options_set_assembly(options: *mut shg_dem_options, n: usize) -> shg_status {
    guard(|| {
        opts_mut(options)?.setup.n = if n == 0 { None } else { Some(n) };
        Ok(())
    })
}

/// Box `[0, x] × [0, y] × [0, z]` (m; `--box X Y Z`).
#[no_mangle]
pub extern "C" fn shg_dem_options_set_box(options: *mut shg_dem_options, x: f64, y: f64, z: f64) -> shg_status {
    guard(|| {
        let o = opts_mut(options)?;
        o.setup.box_size = Some([positive(x, "box x")?, positive(y, "box y")?, positive(z, "box z")?]);
        Ok(())
    })
}

/// Seed of the assembly draw (`--seed`).
#[no_mangle]
pub extern "C" fn shg_dem_options_set_seed(options: *mut shg_dem_options, seed: u64) -> shg_status {
    guard(|| {
        opts_mut(options)?.setup.seed = seed;
        Ok(())
    })
}

/// Step cap of the settling run, ≥ 1 (`--steps`, default 2,000,000).
#[no_mangle]
pub extern "C" fn shg_dem_options_set_steps(options: *mut shg_dem_options, steps: usize) -> shg_status {
    guard(|| {
        let o = opts_mut(options)?;
        if steps == 0 {
            return Err(Error::Param("steps 0: the run needs at least one time step".into()).into());
        }
        o.setup.steps = steps;
        Ok(())
    })
}

/// Young's modulus of the contacts (Pa; `--young`).
#[no_mangle]
pub extern "C" fn shg_dem_options_set_young(options: *mut shg_dem_options, young: f64) -> shg_status {
    guard(|| {
        let o = opts_mut(options)?;
        o.setup.contact.young = positive(young, "Young's modulus")?;
        Ok(())
    })
}

/// Checks a contact parameter by [`crate::dem::Contact::check`] after `f` set it.
fn set_contact(options: *mut shg_dem_options, f: impl FnOnce(&mut crate::dem::Contact)) -> FfiResult<()> {
    let o = opts_mut(options)?;
    let mut c = o.setup.contact;
    f(&mut c);
    c.check()?;
    o.setup.contact = c;
    Ok(())
}

/// Poisson's ratio in [0, 0.5) (`--poisson`, default 0.3).
#[no_mangle]
pub extern "C" fn shg_dem_options_set_poisson(options: *mut shg_dem_options, poisson: f64) -> shg_status {
    guard(|| set_contact(options, |c| c.poisson = poisson))
}

/// Coulomb friction coefficient ≥ 0 (`--friction`, default 0.5).
#[no_mangle]
pub extern "C" fn shg_dem_options_set_friction(options: *mut shg_dem_options, friction: f64) -> shg_status {
    guard(|| set_contact(options, |c| c.friction = friction))
}

/// Normal coefficient of restitution in (0, 1] (`--restitution`, default 0.5).
#[no_mangle]
pub extern "C" fn shg_dem_options_set_restitution(options: *mut shg_dem_options, restitution: f64) -> shg_status {
    guard(|| set_contact(options, |c| c.restitution = restitution))
}

/// Rolling resistance coefficient ≥ 0 (`--rolling-friction`, default 0), written for every
/// format in that code's own rolling model (docs/clump.md).
#[no_mangle]
pub extern "C" fn shg_dem_options_set_rolling_friction(options: *mut shg_dem_options, rolling: f64) -> shg_status {
    guard(|| set_contact(options, |c| c.rolling_friction = rolling))
}

/// Settling criterion: the kinetic energy below `fraction` (in (0, 1)) of its peak
/// (`--settle-ke`, default 1e-3).
#[no_mangle]
pub extern "C" fn shg_dem_options_set_settle_ke(options: *mut shg_dem_options, fraction: f64) -> shg_status {
    guard(|| {
        let o = opts_mut(options)?;
        if !(fraction > 0.0 && fraction < 1.0) {
            return Err(Error::Param(format!("settling fraction {fraction} must be in (0, 1)")).into());
        }
        o.setup.ke_fraction = fraction;
        Ok(())
    })
}

/// Size the container at this target solid fraction in (0, 1) (`--solid-fraction`; 0 clears
/// it, back to the default sizing). An export with both a box and a solid fraction fails.
#[no_mangle]
pub extern "C" fn shg_dem_options_set_solid_fraction(options: *mut shg_dem_options, fraction: f64) -> shg_status {
    guard(|| {
        let o = opts_mut(options)?;
        if fraction == 0.0 {
            o.setup.solid_fraction = None;
            return Ok(());
        }
        if !(fraction > 0.0 && fraction < 1.0) {
            return Err(Error::Param(format!("solid fraction {fraction} must be in (0, 1)")).into());
        }
        o.setup.solid_fraction = Some(fraction);
        Ok(())
    })
}

/// Length unit code: unknown (taken as metres, with a warning; the default).
pub const SHG_UNITS_UNKNOWN: u32 = 0;
/// Length unit code: metres.
pub const SHG_UNITS_M: u32 = 1;
/// Length unit code: millimetres.
pub const SHG_UNITS_MM: u32 = 2;
/// Length unit code: micrometres.
pub const SHG_UNITS_UM: u32 = 3;

/// Length unit of the clumps, the box and the placements (`SHG_UNITS_*`; `--units`): the
/// export converts them to metres. For `shg_dem_export_folder`, `SHG_UNITS_UNKNOWN` takes the
/// unit recorded in the folder.
#[no_mangle]
pub extern "C" fn shg_dem_options_set_units(options: *mut shg_dem_options, units: u32) -> shg_status {
    guard(|| {
        let o = opts_mut(options)?;
        o.setup.units = match units {
            SHG_UNITS_UNKNOWN => None,
            u => Some(
                *crate::sh::LengthUnit::ALL
                    .get(u as usize - 1)
                    .ok_or_else(|| Error::Param(format!("length unit code {u} is not one of SHG_UNITS_* (0..=3)")))?,
            ),
        };
        Ok(())
    })
}

/// Let the DEM code compute mass and inertia itself (`computes` ≠ 0; `--dem-computes-mass`,
/// for verification) instead of ours (0, the default).
#[no_mangle]
pub extern "C" fn shg_dem_options_set_dem_computes_mass(options: *mut shg_dem_options, computes: i32) -> shg_status {
    guard(|| {
        opts_mut(options)?.setup.explicit_mass = computes == 0;
        Ok(())
    })
}

/// Grains already placed by the host instead of the lattice draw: grain i is template
/// `templates[i]` (an index into the clumps of the export) with its centre of mass at
/// `positions[3i..3i+3]` and orientation `quaternions[4i..4i+4]` (`w x y z`, body → world,
/// unit). Needs the box (`shg_dem_options_set_box`); every position must lie in it. YADE,
/// PFC and MercuryDPM use the placements; LIGGGHTS and LAMMPS insert grains themselves and
/// take only the number of each template. `n = 0` clears them.
///
/// # Errors
/// `SHG_ERR_PARAM` for a non-finite number, `SHG_ERR_BAD_SIZE` on overflow,
/// `SHG_ERR_NULL_ARGUMENT` (the rest is checked at export).
#[no_mangle]
pub extern "C" fn shg_dem_options_set_placements(
    options: *mut shg_dem_options,
    templates: *const u32,
    positions: *const f64,
    quaternions: *const f64,
    n: usize,
) -> shg_status {
    guard(|| {
        let o = opts_mut(options)?;
        if n == 0 {
            o.setup.placements = None;
            return Ok(());
        }
        let t = slice(templates, n, "templates")?;
        let p = slice(positions, mul(n, 3, "positions")?, "positions")?;
        let q = slice(quaternions, mul(n, 4, "quaternions")?, "quaternions")?;
        if !p.iter().chain(q).all(|v| v.is_finite()) {
            return Err(Error::Param("placements: positions and quaternions must be finite".into()).into());
        }
        let g = (0..n)
            .map(|i| Placed {
                template: t[i] as usize,
                position: [p[3 * i], p[3 * i + 1], p[3 * i + 2]],
                quaternion: [q[4 * i], q[4 * i + 1], q[4 * i + 2], q[4 * i + 3]],
            })
            .collect();
        o.setup.placements = Some(g);
        Ok(())
    })
}

/// Writes the DEM input files for `n_clumps` clumps into the folder `dir` (created if
/// needed; every file written atomically) and the number of files into `*out_files`.
/// `names` (NULL: `clump_0000`, …) names the templates in file names and comments: letters,
/// digits, `-`, `_` and `.` only. Each clump is re-framed on its union's principal axes, as
/// `shgrain export-dem` does with clump files.
///
/// # Errors
/// `SHG_ERR_EMPTY` (no clumps, N = 0), `SHG_ERR_PARAM` (bad name, a box too small for the
/// lattice, placements outside the box or naming unknown templates), `SHG_ERR_MISMATCH`
/// (placements vs N), `SHG_ERR_IO`, `SHG_ERR_NULL_ARGUMENT`.
#[no_mangle]
pub extern "C" fn shg_dem_export(
    clumps: *const *const shg_clump,
    names: *const *const c_char,
    n_clumps: usize,
    options: *const shg_dem_options,
    dir: *const c_char,
    out_files: *mut usize,
) -> shg_status {
    guard(|| {
        let cl = slice(clumps, n_clumps, "clumps")?;
        let o = arg(options, "options")?;
        let d = path_arg(dir, "dir")?;
        let of = out(out_files, "out_files")?;
        let nm = if names.is_null() { None } else { Some(slice(names, n_clumps, "names")?) };
        if cl.is_empty() {
            return Err(Error::Empty("no clumps to export".into()).into());
        }
        let mut templates = Vec::with_capacity(cl.len());
        for (i, &c) in cl.iter().enumerate() {
            let c = clump_ref(c, "clumps[i]")?;
            let name = match nm {
                Some(v) => super::cstr_arg(v[i], "names[i]")?.to_string(),
                None => format!("clump_{i:04}"),
            };
            if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c)) {
                return Err(Error::Param(format!("clump name {name:?}: use letters, digits, '-', '_' and '.' only")).into());
            }
            templates.push(Template::new(&name, &c.spheres)?);
        }
        let s = crate::dem::setup(templates, &o.setup)?;
        *of = crate::io::dem::write_dem(&d, o.format, &s, &[])?;
        Ok(())
    })
}

/// `shgrain export-dem <clumps_dir> -o <dir>`: reads a clump folder written by
/// `shgrain clump` (every `.txt` file a template, every `.anm` file copied) and writes the DEM
/// input files into `dir`; the number of files goes to `*out_files`.
///
/// # Errors
/// As `shg_dem_export`, plus `SHG_ERR_PARSE` for a bad clump file (file and line named).
#[no_mangle]
pub extern "C" fn shg_dem_export_folder(
    clumps_dir: *const c_char,
    options: *const shg_dem_options,
    dir: *const c_char,
    out_files: *mut usize,
) -> shg_status {
    guard(|| {
        let c = path_arg(clumps_dir, "clumps_dir")?;
        let o = arg(options, "options")?;
        let d = path_arg(dir, "dir")?;
        let of = out(out_files, "out_files")?;
        *of = crate::io::dem::export_folder(&c, o.format, &o.setup, &d)?.1;
        Ok(())
    })
}
