//! Beyond one machine (issue 17): `--shard` + `shgrain merge` give the single run's bytes for
//! every batch command; SIGKILLs at random moments then `--resume` give the same bytes and redo
//! less; concurrent writers are refused; no temporary file is left; torn CSV/sidecar pairs are
//! detected; duplicate output names are refused; and a real one-node Slurm cluster runs
//! fit → describe → sample → clump of 1,000 grains in array jobs (SKIPPED where it cannot start).

use crate::common::shgrain_bin;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn s(p: impl AsRef<Path>) -> String {
    p.as_ref().display().to_string()
}

/// Runs shgrain with `args` in `cwd`; returns the exit code and stderr.
fn sh(cwd: &Path, args: &[String]) -> (i32, String) {
    let o = Command::new(shgrain_bin()).current_dir(cwd).args(args).output().unwrap();
    (o.status.code().unwrap_or(-1), String::from_utf8_lossy(&o.stderr).into_owned())
}

fn ok(cwd: &Path, args: &[String]) -> String {
    let (code, err) = sh(cwd, args);
    assert_eq!(code, 0, "shgrain {args:?} failed: {err}");
    err
}

fn words(w: &[&str]) -> Vec<String> {
    w.iter().map(|x| x.to_string()).collect()
}

/// Manufactured meshes (a mix of five families, `per_family` each), their fit, `.anm` files and
/// a gaussian model, in one temporary folder.
struct Fixture {
    dir: tempfile::TempDir,
    meshes: Vec<String>,
    anms: Vec<String>,
}

fn fixture(per_family: usize, resolution: usize) -> Fixture {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let n = per_family.to_string();
    let res = resolution.to_string();
    ok(
        d,
        &words(&[
            "manufacture",
            "--mix",
            "-n",
            &n,
            "--lmax",
            "6",
            "--resolution",
            &res,
            "--seed",
            "3",
            "--meshes",
            "meshes",
            "-o",
            "man.csv",
        ]),
    );
    let mut meshes: Vec<String> = std::fs::read_dir(d.join("meshes")).unwrap().map(|e| s(e.unwrap().path())).collect();
    meshes.sort();
    let mut fit = words(&["fit", "--lmax", "6", "-o", "fit.csv"]);
    fit.extend(meshes.iter().cloned());
    ok(d, &fit);
    ok(d, &words(&["convert", "fit.csv", "-o", "anm"]));
    let mut anms: Vec<String> = std::fs::read_dir(d.join("anm")).unwrap().map(|e| s(e.unwrap().path())).collect();
    anms.sort();
    ok(d, &words(&["model", "fit", "fit.csv", "--model", "gaussian", "-o", "model.json"]));
    Fixture { dir, meshes, anms }
}

/// A batch command under test: its arguments for output base `b` (no `--shard`/`--resume`),
/// the paths it writes, and the output flags `shgrain merge` needs.
#[allow(clippy::type_complexity)] // three closures, each named by its field
struct Case {
    name: &'static str,
    args: Box<dyn Fn(&Fixture, &str) -> Vec<String>>,
    outputs: Box<dyn Fn(&str) -> Vec<String>>,
    merge: Box<dyn Fn(&str) -> Vec<String>>,
}

fn cases() -> Vec<Case> {
    let csv_out = |b: &str| vec![format!("{b}.csv")];
    let pair_out = |b: &str| vec![format!("{b}.csv"), format!("{b}.csv.json")];
    let csv_merge = |b: &str| words(&["-o", &format!("{b}.csv")]);
    let dir_out = |b: &str| vec![b.to_string()];
    let dir_merge = |b: &str| words(&["-o", b]);
    let with = |head: &[&str], inputs: &[String], tail: Vec<String>| {
        let mut v = words(head);
        v.extend(inputs.iter().cloned());
        v.extend(tail);
        v
    };
    vec![
        Case {
            name: "triage",
            args: Box::new(move |f, b| with(&["triage"], &f.meshes, words(&["-o", &format!("{b}.csv")]))),
            outputs: Box::new(csv_out),
            merge: Box::new(csv_merge),
        },
        Case {
            name: "fit",
            args: Box::new(move |f, b| {
                with(&["fit", "--lmax", "6"], &f.meshes, words(&["-o", &format!("{b}.csv"), "--frames", &format!("{b}.frames.csv")]))
            }),
            outputs: Box::new(|b| vec![format!("{b}.csv"), format!("{b}.csv.json"), format!("{b}.frames.csv")]),
            merge: Box::new(|b| words(&["-o", &format!("{b}.csv"), "--frames", &format!("{b}.frames.csv")])),
        },
        Case {
            name: "describe",
            args: Box::new(|_, b| words(&["describe", "fit.csv", "--oversampling", "1.5", "-o", &format!("{b}.csv")])),
            outputs: Box::new(csv_out),
            merge: Box::new(csv_merge),
        },
        Case {
            name: "convert-to-anm",
            args: Box::new(|_, b| words(&["convert", "fit.csv", "-o", b])),
            outputs: Box::new(dir_out),
            merge: Box::new(dir_merge),
        },
        Case {
            name: "convert-to-csv",
            args: Box::new(move |f, b| with(&["convert"], &f.anms, words(&["-o", &format!("{b}.csv")]))),
            outputs: Box::new(pair_out),
            merge: Box::new(csv_merge),
        },
        Case {
            name: "clump",
            args: Box::new(|_, b| words(&["clump", "fit.csv", "--spheres", "3", "--voxels", "14", "--resolution", "6", "-o", b])),
            outputs: Box::new(dir_out),
            merge: Box::new(dir_merge),
        },
        Case {
            name: "sample",
            args: Box::new(|_, b| {
                words(&[
                    "sample",
                    "model.json",
                    "-n",
                    "1500",
                    "--seed",
                    "5",
                    "--resolution",
                    "3",
                    "-o",
                    &format!("{b}.csv"),
                    "--meshes",
                    &format!("{b}.meshes"),
                ])
            }),
            outputs: Box::new(|b| vec![format!("{b}.csv"), format!("{b}.csv.json"), format!("{b}.meshes")]),
            merge: Box::new(|b| words(&["-o", &format!("{b}.csv"), "--meshes", &format!("{b}.meshes")])),
        },
        Case {
            name: "reconstruct",
            args: Box::new(|_, b| words(&["reconstruct", "fit.csv", "--resolution", "5", "-o", b])),
            outputs: Box::new(dir_out),
            merge: Box::new(dir_merge),
        },
    ]
}

/// The bytes of every output (files, and folders file by file), keyed by position and name.
fn snapshot(cwd: &Path, outputs: &[String]) -> BTreeMap<String, Vec<u8>> {
    let mut m = BTreeMap::new();
    for (k, o) in outputs.iter().enumerate() {
        let p = cwd.join(o);
        if p.is_dir() {
            for e in std::fs::read_dir(&p).unwrap() {
                let e = e.unwrap();
                m.insert(format!("{k}/{}", e.file_name().to_string_lossy()), std::fs::read(e.path()).unwrap());
            }
        } else {
            m.insert(format!("{k}"), std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display())));
        }
    }
    m
}

fn remove(cwd: &Path, outputs: &[String]) {
    for o in outputs {
        let p = cwd.join(o);
        let _ = if p.is_dir() { std::fs::remove_dir_all(&p) } else { std::fs::remove_file(&p) };
    }
}

/// Files that a finished run must not leave: temporaries, journals, locks.
fn leftovers(dir: &Path) -> Vec<String> {
    let mut bad = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let e = e.unwrap();
            let n = e.file_name().to_string_lossy().into_owned();
            if e.path().is_dir() {
                stack.push(e.path());
            } else if n.contains(".tmp-") || n.ends_with(".journal") || n.ends_with(".lock") {
                bad.push(s(e.path()));
            }
        }
    }
    bad
}

fn with_flags(mut v: Vec<String>, extra: &[&str]) -> Vec<String> {
    v.extend(words(extra));
    v
}

#[test]
fn shards_merged_in_any_order_equal_the_single_run_for_every_command() {
    let f = fixture(5, 6);
    let d = f.dir.path();
    for c in cases() {
        let single = format!("{}-single", c.name);
        ok(d, &(c.args)(&f, &single));
        let n = 3;
        let shards: Vec<String> = (0..n).map(|i| format!("{}-shard{i}", c.name)).collect();
        for (i, b) in shards.iter().enumerate() {
            ok(d, &with_flags((c.args)(&f, b), &["--shard", &format!("{i}/{n}")]));
        }
        let merged = format!("{}-merged", c.name);
        let mut m = words(&["merge"]);
        for i in [2, 0, 1] {
            m.push((c.outputs)(&shards[i])[0].clone());
        }
        m.extend((c.merge)(&merged));
        ok(d, &m);
        let a = snapshot(d, &(c.outputs)(&single));
        let b = snapshot(d, &(c.outputs)(&merged));
        assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>(), "{}: files differ", c.name);
        for (k, v) in &a {
            assert!(v == &b[k], "{}: {k} differs between the single run and the merged shards", c.name);
        }
        assert!(a.len() >= (c.outputs)(&single).len());
        // a missing shard is named; shards of different runs are refused
        let mut m = words(&["merge"]);
        m.push((c.outputs)(&shards[0])[0].clone());
        m.push((c.outputs)(&shards[2])[0].clone());
        m.extend((c.merge)(&format!("{}-bad", c.name)));
        let (code, err) = sh(d, &m);
        assert!(code != 0 && err.contains("missing shard 1 of 3"), "{}: {err}", c.name);
    }
    let (code, err) = sh(d, &words(&["merge", "fit-shard0.csv", "triage-shard1.csv", "triage-shard2.csv", "-o", "x.csv"]));
    assert!(code != 0 && err.contains("different runs"), "{err}");
    // the same command with other options is another run
    ok(
        d,
        &with_flags(
            words(&["triage", "--allow-open-shell", "-o", "t2.csv"]).into_iter().chain(f.meshes.iter().cloned()).collect(),
            &["--shard", "1/3"],
        ),
    );
    let (code, err) = sh(d, &words(&["merge", "triage-shard0.csv", "t2.csv", "triage-shard2.csv", "-o", "x.csv"]));
    assert!(code != 0 && err.contains("different runs"), "{err}");
    assert_eq!(leftovers(d), Vec::<String>::new());
}

/// Lines in a journal (after its header): the inputs it records as done.
fn journal_lines(p: &Path) -> usize {
    std::fs::read(p).map(|b| b.iter().filter(|&&c| c == b'\n').count().saturating_sub(1)).unwrap_or(0)
}

#[test]
fn sigkill_at_random_moments_then_resume_gives_the_same_bytes() {
    let f = fixture(8, 8);
    let d = f.dir.path();
    // a small deterministic generator for the kill moments
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut rand = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for c in cases() {
        let b = format!("{}-k", c.name);
        let outs = (c.outputs)(&b);
        let t0 = Instant::now();
        ok(d, &(c.args)(&f, &b));
        let t_ref = t0.elapsed();
        let reference = snapshot(d, &outs);
        let journal = d.join(format!("{}.journal", outs[0]));
        let mut resumed_some = false;
        for trial in 0..5 {
            remove(d, &outs);
            let mut child =
                Command::new(shgrain_bin()).current_dir(d).args((c.args)(&f, &b)).stderr(std::process::Stdio::null()).spawn().unwrap();
            // trials 0-3: kill once the journal holds a random number of finished inputs (and
            // a random moment later); trial 4: at a random moment of the reference run time
            let start = Instant::now();
            if trial < 4 {
                let want = 1 + (rand() * 3.0) as usize;
                while journal_lines(&journal) < want && start.elapsed() < 4 * t_ref + Duration::from_secs(2) {
                    if child.try_wait().unwrap().is_some() {
                        break;
                    }
                    std::thread::sleep(Duration::from_micros(200));
                }
                std::thread::sleep(Duration::from_micros((rand() * 3000.0) as u64));
            } else {
                std::thread::sleep(t_ref.mul_f64(rand()));
            }
            child.kill().unwrap(); // SIGKILL
            child.wait().unwrap();
            let err = ok(d, &with_flags((c.args)(&f, &b), &["--resume"]));
            if let Some(l) = err.lines().find(|l| l.contains("resuming:")) {
                let k: usize = l.split("resuming: ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
                let n: usize = l.split(" of ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
                resumed_some |= k > 0 && k < n;
            }
            let got = snapshot(d, &outs);
            assert_eq!(got.keys().collect::<Vec<_>>(), reference.keys().collect::<Vec<_>>(), "{} trial {trial}", c.name);
            for (k, v) in &reference {
                assert!(v == &got[k], "{} trial {trial}: {k} differs from the uninterrupted run", c.name);
            }
            assert_eq!(leftovers(d), Vec::<String>::new(), "{} trial {trial}", c.name);
        }
        assert!(resumed_some, "{}: no kill left finished work for --resume to keep", c.name);
    }
}

#[test]
fn a_second_writer_of_the_same_output_is_refused() {
    let f = fixture(2, 6);
    let d = f.dir.path();
    let lock = shgrain::io::atomic::OutputLock::acquire(&d.join("held.csv")).unwrap();
    let mut args = words(&["fit", "--lmax", "4", "-o", "held.csv"]);
    args.extend(f.meshes.iter().cloned());
    let (code, err) = sh(d, &args);
    assert!(code != 0 && err.contains("another shgrain process is writing"), "{err}");
    assert!(!d.join("held.csv").exists());
    drop(lock);
    // races of two real writers (lmax 4 and 6) of one output: whatever interleaving, the pair on
    // disk is one run's, and a refused writer says so
    for race in 0..10 {
        let spawn = |lmax: &str| {
            let mut a = words(&["fit", "--lmax", lmax, "-o", "race.csv"]);
            a.extend(f.meshes.iter().cloned());
            Command::new(shgrain_bin()).current_dir(d).args(a).stderr(std::process::Stdio::piped()).spawn().unwrap()
        };
        let (a, b) = (spawn("4"), spawn("6"));
        for (ch, lmax) in [(a, 4), (b, 6)] {
            let o = ch.wait_with_output().unwrap();
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(o.status.success() || err.contains("another shgrain process is writing"), "race {race} lmax {lmax}: {err}");
        }
        let t = shgrain::io::coeffs::read_coeff_table(&d.join("race.csv")).unwrap();
        assert!(t.conventions.lmax == 4 || t.conventions.lmax == 6);
    }
    assert_eq!(leftovers(d), Vec::<String>::new());
}

#[test]
fn torn_pairs_are_detected() {
    let f = fixture(1, 6);
    let d = f.dir.path();
    let fit = |lmax: &str, os: &str, out: &str| {
        let mut a = words(&["fit", "--lmax", lmax, "--oversampling", os, "-o", out]);
        a.extend(f.meshes.iter().cloned());
        ok(d, &a);
    };
    fit("6", "2", "a.csv");
    fit("4", "2", "b.csv");
    fit("6", "3", "c.csv");
    // a new sidecar beside an old CSV (a kill between the two renames), of another lmax and of
    // the same lmax
    for (csv, from) in [("b.csv", "a.csv.json"), ("c.csv", "a.csv.json")] {
        std::fs::copy(d.join(from), d.join(format!("{csv}.json"))).unwrap();
        let e = shgrain::io::coeffs::read_coeff_table(&d.join(csv)).unwrap_err().to_string();
        assert!(e.contains("torn") && e.contains(csv), "{e}");
        let (code, err) = sh(d, &words(&["describe", csv, "-o", "x.csv"]));
        assert!(code != 0 && err.contains("torn"), "{err}");
    }
    // one changed byte of a CSV is a torn pair too
    let mut bytes = std::fs::read(d.join("a.csv")).unwrap();
    let k = bytes.len() - 3;
    bytes[k] = if bytes[k] == b'1' { b'2' } else { b'1' };
    std::fs::write(d.join("a.csv"), bytes).unwrap();
    let e = shgrain::io::coeffs::read_coeff_table(&d.join("a.csv")).unwrap_err().to_string();
    assert!(e.contains("torn"), "{e}");
}

#[test]
fn duplicate_output_names_are_an_error_naming_both_inputs() {
    let f = fixture(1, 6);
    let d = f.dir.path();
    for sub in ["x", "y"] {
        std::fs::create_dir_all(d.join(sub)).unwrap();
        std::fs::copy(&f.meshes[0], d.join(sub).join("g.stl")).unwrap();
    }
    let (code, err) = sh(d, &words(&["fit", "x/g.stl", "y/g.stl", "-o", "dup.csv"]));
    assert!(code != 0 && err.contains("x/g.stl") && err.contains("y/g.stl"), "{err}");
    assert!(!d.join("dup.csv").exists());
    let (code, err) = sh(d, &words(&["clump", "x/g.stl", "y/g.stl", "--spheres", "2", "-o", "cl"]));
    assert!(code != 0 && err.contains("x/g.stl") && err.contains("y/g.stl"), "{err}");
}

/// Starts the one-node cluster of `.ci/slurm.sh` in `dir`; `Err(reason)` when it cannot.
fn slurm_up(dir: &Path) -> Result<String, String> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join(".ci/slurm.sh");
    let o = Command::new("bash").arg(&script).arg("up").arg(dir).output().map_err(|e| format!("bash: {e}"))?;
    if !o.status.success() {
        return Err(String::from_utf8_lossy(&o.stderr).trim().to_string());
    }
    let out = String::from_utf8_lossy(&o.stdout);
    out.lines().find_map(|l| l.strip_prefix("SLURM_CONF=")).map(str::to_string).ok_or_else(|| "no SLURM_CONF printed".into())
}

struct SlurmDown(PathBuf);
impl Drop for SlurmDown {
    fn drop(&mut self) {
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join(".ci/slurm.sh");
        let _ = Command::new("bash").arg(script).arg("down").arg(&self.0).status();
    }
}

/// 1,000 manufactured grains (720-face meshes, lmax 6) through fit → describe → model →
/// sample → clump: as Slurm array jobs of 4 shards with dependent merges
/// (examples/slurm/pipeline.sh), and on one machine; every output equal byte for byte.
#[test]
fn slurm_array_pipeline_equals_the_single_machine_run() {
    let f = fixture(200, 6);
    let d = f.dir.path();
    let sdir = tempfile::tempdir().unwrap();
    let conf = match slurm_up(&sdir.path().join("cluster")) {
        Ok(c) => c,
        Err(why) => {
            crate::common::skip(format_args!(
                "no one-node Slurm cluster could start ({why}); .ci/install-slurm.sh installs it, the test needs root"
            ));
            return;
        }
    };
    let _down = SlurmDown(sdir.path().join("cluster"));
    assert_eq!(f.meshes.len(), 1000);
    let t0 = Instant::now();
    let w = d.join("slurm");
    let pipeline = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/slurm/pipeline.sh");
    let o = Command::new("bash")
        .arg(&pipeline)
        .arg("4")
        .arg(&w)
        .args(&f.meshes)
        .env("SLURM_CONF", &conf)
        .env("SHGRAIN", shgrain_bin())
        .env("CLUMP_ARGS", "--spheres 4 --voxels 16 --resolution 6")
        .output()
        .unwrap();
    assert!(o.status.success(), "pipeline.sh: {}", String::from_utf8_lossy(&o.stderr));
    // wait for the last merge (no accounting: the job leaves squeue when it ends)
    let deadline = Instant::now() + Duration::from_secs(600);
    loop {
        let q = Command::new("squeue").args(["-h", "-o", "%i %T %r"]).env("SLURM_CONF", &conf).output().unwrap();
        let q = String::from_utf8_lossy(&q.stdout).to_string();
        if q.contains("DependencyNeverSatisfied") {
            let logs: Vec<String> = std::fs::read_dir(w.join("logs"))
                .unwrap()
                .map(|e| {
                    format!("{}: {}", e.as_ref().unwrap().path().display(), std::fs::read_to_string(e.unwrap().path()).unwrap_or_default())
                })
                .collect();
            panic!("a stage failed:\n{q}\n{}", logs.join("\n"));
        }
        if q.trim().is_empty() {
            break;
        }
        assert!(Instant::now() < deadline, "the Slurm pipeline did not finish in 10 minutes: {q}");
        std::thread::sleep(Duration::from_millis(500));
    }
    let slurm_time = t0.elapsed();
    // the same stages on one machine, in a folder of the same layout
    let one = d.join("one");
    std::fs::create_dir_all(&one).unwrap();
    let t1 = Instant::now();
    let mut fit = words(&["fit", "--lmax", "6", "--frames", "frames.csv", "-o", "fit.csv"]);
    fit.extend(f.meshes.iter().cloned());
    ok(&one, &fit);
    ok(&one, &words(&["describe", "fit.csv", "--oversampling", "1.5", "-o", "describe.csv"]));
    ok(&one, &words(&["model", "fit", "fit.csv", "--model", "gaussian", "-o", "model.json"]));
    ok(&one, &words(&["sample", "model.json", "-n", "1000", "--seed", "1", "-o", "sample.csv"]));
    ok(&one, &words(&["clump", "sample.csv", "--spheres", "4", "--voxels", "16", "--resolution", "6", "-o", "clump"]));
    eprintln!("slurm pipeline {:.1} s (4 shards per stage), single machine {:.1} s", slurm_time.as_secs_f64(), t1.elapsed().as_secs_f64());
    let outs = words(&["fit.csv", "fit.csv.json", "frames.csv", "describe.csv", "model.json", "sample.csv", "sample.csv.json", "clump"]);
    let a = snapshot(&one, &outs);
    let b = snapshot(&w, &outs);
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    assert!(a.len() > 2000, "{} files", a.len());
    for (k, v) in &a {
        assert!(v == &b[k], "{k} differs between the Slurm run and the single-machine run");
    }
}
