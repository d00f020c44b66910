//! The settling run of the LAMMPS-family scripts (LIGGGHTS and LAMMPS share the input
//! language): chunks of [`Setup::check_every`] steps until the kinetic energy falls below
//! [`Setup::ke_fraction`] of its peak or the step cap is reached, a `SHGRAIN-KE step=<n>
//! ke=<J>` line after every chunk, then the report: `SHGRAIN-SETTLED`, `SHGRAIN-BED
//! height=<m> solid_fraction=<φ> grains=<n>` and one `SHGRAIN-COUNT template=<k> grains=<n>`
//! per template, and an error exit (after a `SHGRAIN-ERROR:` line) when a grain is missing
//! (lost through a wall, or never inserted) or the run did not settle.
//!
//! Each template's spheres carry their own atom type (template `j` of the mix = type `j + 1`),
//! so the grains of each template are counted as atoms of its type over its sphere count. The
//! bed height is the highest sphere top; the solid fraction is the grains' volume over
//! `X·Y·height` (the bulk fraction of the container the bed fills, walls and top included).

use super::Setup;

/// What a LAMMPS-family script supplies to the loop.
pub struct Family<'a> {
    /// Compute commands that define the kinetic-energy computes (translational + rotational),
    /// each a global scalar.
    pub ke_computes: &'a str,
    /// Names of those computes, summed into the kinetic energy.
    pub ke_names: &'a [&'a str],
    /// A command that stops the script with a non-zero exit status.
    pub stop: &'a str,
}

/// The computes, variables and thermo settings the loop needs; insert before the first run.
/// Atom type `j + 1` is template `used[j]` of `s` (its sphere count and volume in m³ count
/// the grains and their volume).
pub fn prelude(f: &Family, s: &Setup, used: &[usize]) -> String {
    let spheres: Vec<usize> = used.iter().map(|&t| s.templates[t].spheres.len()).collect();
    let volumes: Vec<f64> = used.iter().map(|&t| s.templates[t].volume).collect();
    let k = spheres.len();
    let mut o = String::from("# settling diagnostics (shgrain): kinetic energy, grains per template, bed top\n");
    o += f.ke_computes;
    for j in 1..=k {
        o += &format!("variable shg_is{j} atom type=={j}\n");
    }
    o += "compute shg_cnt all reduce sum";
    for j in 1..=k {
        o += &format!(" v_shg_is{j}");
    }
    o += "\ncompute shg_rad all property/atom radius\nvariable shg_top atom z+c_shg_rad\ncompute shg_zt all reduce max v_shg_top\n";
    o += &format!("variable shg_ke equal {}\n", f.ke_names.iter().map(|n| format!("c_{n}")).collect::<Vec<_>>().join("+"));
    let n_expr: Vec<String> = (1..=k).map(|j| format!("c_shg_cnt[{j}]/{}", spheres[j - 1])).collect();
    let v_expr: Vec<String> = (1..=k).map(|j| format!("c_shg_cnt[{j}]/{}*{:.12e}", spheres[j - 1], volumes[j - 1])).collect();
    o += &format!("variable shg_n equal {}\n", n_expr.join("+"));
    o += &format!("variable shg_vol equal {}\n", v_expr.join("+"));
    o += "variable shg_step equal step\n";
    o += "thermo_style custom step atoms";
    for n in f.ke_names {
        o += &format!(" c_{n}");
    }
    o += " c_shg_zt";
    for j in 1..=k {
        o += &format!(" c_shg_cnt[{j}]");
    }
    o += "\n";
    o
}

/// The loop and the report; `n` grains expected, `dt` the time step, `dumps` the commands
/// that write the final state (run after the loop, before the checks).
pub fn run_and_report(f: &Family, s: &Setup, n: usize, dt: f64, every: usize, dumps: &str) -> String {
    let [bx, by, _] = s.box_size;
    let chunks = s.max_steps.div_ceil(every).max(1);
    let mut o = format!(
        "# settle: {every}-step chunks until the kinetic energy < {frac:e} x its peak, at most {cap} steps\n",
        frac = s.ke_fraction,
        cap = chunks * every
    );
    o += &format!("thermo {every}\nthermo_modify lost error norm no\n");
    // (an `if` compares numbers only: the limit is a variable of its own)
    o += &format!("variable shg_peak equal 0.0\nvariable shg_settled equal 0\nvariable shg_lim equal v_shg_peak*{:e}\n", s.ke_fraction);
    o += &format!("variable shg_chunk loop {chunks}\nlabel shg_loop\nrun {every} post no\n");
    o += "print \"SHGRAIN-KE step=${shg_step} ke=${shg_ke}\"\n";
    let missing = format!(
        "print 'SHGRAIN-ERROR: ${{shg_n}} of {n} grains in the box (a grain was lost, or the insertion region could not hold them all)'"
    );
    o += &format!("if \"${{shg_n}} < {}\" then \"{missing}\" \"{}\"\n", n as f64 - 0.5, f.stop);
    o += "if \"${shg_ke} > ${shg_peak}\" then \"variable shg_peak equal ${shg_ke}\"\n";
    o += "if \"${shg_ke} < ${shg_lim}\" then \"variable shg_settled equal 1\" \"jump SELF shg_done\"\n";
    o += "next shg_chunk\njump SELF shg_loop\nlabel shg_done\n";
    o += &format!("variable shg_time equal step*{dt:e}\n");
    o += "variable shg_h equal c_shg_zt\n";
    o += &format!("variable shg_phi equal v_shg_vol/({:.12e}*c_shg_zt)\n", bx * by);
    o += dumps;
    o += "print \"SHGRAIN-SETTLED settled=${shg_settled} step=${shg_step} time=${shg_time} ke=${shg_ke} peak=${shg_peak}\"\n";
    o += "print \"SHGRAIN-BED height=${shg_h} solid_fraction=${shg_phi} grains=${shg_n}\"\n";
    for j in 1..=s.used().len() {
        o += &format!("variable shg_n{j} equal c_shg_cnt[{j}]/{}\n", s.templates[s.used()[j - 1]].spheres.len());
        o += &format!("print \"SHGRAIN-COUNT template={} grains=${{shg_n{j}}}\"\n", s.used()[j - 1]);
    }
    o += &format!("if \"${{shg_n}} < {}\" then \"{missing}\" \"{}\"\n", n as f64 - 0.5, f.stop);
    o += &format!(
        "if \"${{shg_settled}} == 0\" then \"print 'SHGRAIN-ERROR: not settled within {} steps: kinetic energy ${{shg_ke}} J, peak ${{shg_peak}} J'\" \"{}\"\n",
        chunks * every,
        f.stop
    );
    o += "print \"SHGRAIN-RUN-COMPLETE\"\n";
    o
}
