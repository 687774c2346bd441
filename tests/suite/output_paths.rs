//! No command replaces or writes through an output path that is not a regular file: a symbolic
//! link, a FIFO, a device (`/dev/full`) or a directory named as a file is refused with a non-zero
//! exit and a message naming the path, and stays what it was (a symlink's target keeps its
//! content, nothing blocks on a FIFO). `--format c --out X.c` does not create a directory `X.c`.

use std::ffi::OsStr;
use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

const POLICY: &str = "tests/data/vtol2d_slow_improved.safetensors";
const FLIGHT: &str = "results/office_fast_min_time_stage6/fly_final/trajectory.json";

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flyonic-outputs-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `flyonic ARGS…` from the crate root: exit code and stderr. A run that blocks (on a FIFO) is
/// killed after a minute and fails the test.
fn flyonic<S: AsRef<OsStr>>(args: &[S]) -> (Option<i32>, String) {
    static RUNS: AtomicUsize = AtomicUsize::new(0);
    let log = std::env::temp_dir().join(format!(
        "flyonic-outputs-{}-{}.log",
        std::process::id(),
        RUNS.fetch_add(1, Ordering::Relaxed)
    ));
    let mut child = Command::new(env!("CARGO_BIN_EXE_flyonic"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&log).unwrap())
        .spawn()
        .unwrap();
    let t = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("flyonic blocked for a minute (writing into a FIFO?)");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    (status.code(), std::fs::read_to_string(&log).unwrap())
}

/// What an output path is before the command runs.
#[derive(Clone, Copy, Debug)]
enum Special {
    /// A symbolic link to a regular file holding `keep`.
    Symlink,
    /// A FIFO (a reader-less write would block).
    Fifo,
}

/// Make `path` a `kind`.
fn make(path: &Path, kind: Special) {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).unwrap();
    }
    match kind {
        Special::Symlink => {
            let target = path.with_extension("target");
            std::fs::write(&target, "keep").unwrap();
            std::os::unix::fs::symlink(&target, path).unwrap();
        }
        Special::Fifo => {
            let c = std::ffi::CString::new(path.as_os_str().as_encoded_bytes()).unwrap();
            // SAFETY: a valid NUL-terminated path.
            assert_eq!(
                unsafe { libc::mkfifo(c.as_ptr(), 0o644) },
                0,
                "mkfifo {}",
                path.display()
            );
        }
    }
}

/// The command failed naming `path`, and `path` is still a `kind` (a symlink's target unchanged).
fn assert_refused(code: Option<i32>, err: &str, path: &Path, kind: Special) {
    assert!(code.is_some_and(|c| c != 0), "exit {code:?}: {err}");
    let name = path.file_name().unwrap().to_string_lossy();
    assert!(
        err.contains(&*name),
        "the message names {}: {err}",
        path.display()
    );
    let ft = std::fs::symlink_metadata(path).unwrap().file_type();
    match kind {
        Special::Symlink => {
            assert!(ft.is_symlink(), "{} is still a symlink", path.display());
            let target = std::fs::read_to_string(path.with_extension("target")).unwrap();
            assert_eq!(target, "keep", "the link's target is untouched");
        }
        Special::Fifo => assert!(ft.is_fifo(), "{} is still a FIFO", path.display()),
    }
}

fn os(p: &Path) -> &OsStr {
    p.as_os_str()
}

/// `flyonic ARGS… --out P` for P = `/dev/full`, a symlink and a FIFO (named `<kind>.<ext>` in a
/// scratch folder `name`): each is refused, naming P, and stays what it was.
fn refuses_a_device_a_symlink_and_a_fifo(name: &str, ext: &str, args: &[&str]) {
    let with_out = |out: &OsStr| {
        let mut a: Vec<&OsStr> = args.iter().map(OsStr::new).collect();
        a.extend([OsStr::new("--out"), out]);
        flyonic(&a)
    };
    let (code, err) = with_out("/dev/full".as_ref());
    assert!(
        code.is_some_and(|c| c != 0) && err.contains("/dev/full"),
        "{code:?}: {err}"
    );
    assert!(std::fs::metadata("/dev/full")
        .unwrap()
        .file_type()
        .is_char_device());
    let d = scratch(name);
    for kind in [Special::Symlink, Special::Fifo] {
        let out = d.join(format!("{kind:?}.{ext}"));
        make(&out, kind);
        let (code, err) = with_out(os(&out));
        assert_refused(code, &err, &out, kind);
    }
}

#[test]
fn onnx_export_refuses_a_device_a_symlink_and_a_fifo() {
    refuses_a_device_a_symlink_and_a_fifo("onnx", "onnx", &["export", POLICY, "--format", "onnx"]);
}

/// `flyonic export POLICY --format c --out OUT`: exit code and stderr.
fn export_c(out: &Path) -> (Option<i32>, String) {
    flyonic(&[
        os(Path::new("export")),
        os(Path::new(POLICY)),
        "--format".as_ref(),
        "c".as_ref(),
        "--out".as_ref(),
        os(out),
    ])
}

#[test]
fn c_export_refuses_a_symlinked_header_and_writes_neither_file() {
    let d = scratch("c-header");
    let header = d.join("flyonic_policy.h");
    make(&header, Special::Symlink);
    let (code, err) = export_c(&d);
    assert_refused(code, &err, &header, Special::Symlink);
    assert!(
        !d.join("flyonic_policy.c").exists(),
        "the source is not written either"
    );
    // A FIFO as the source: the header is not written before the source is refused.
    let d = scratch("c-source");
    let source = d.join("flyonic_policy.c");
    make(&source, Special::Fifo);
    let (code, err) = export_c(&d);
    assert_refused(code, &err, &source, Special::Fifo);
    assert!(!d.join("flyonic_policy.h").exists());
}

#[test]
fn c_export_out_names_a_directory_not_a_file() {
    let d = scratch("c-out");
    for name in ["policy.c", "policy.h"] {
        let out = d.join(name);
        let (code, err) = export_c(&out);
        assert!(code.is_some_and(|c| c != 0), "{err}");
        assert!(
            err.contains("--out") && err.contains(name) && err.contains("directory"),
            "{err}"
        );
        assert!(!out.exists(), "no directory {name} is created");
    }
    // An existing regular file as --out.
    let file = d.join("notes.txt");
    std::fs::write(&file, "keep").unwrap();
    let (code, err) = export_c(&file);
    assert!(code.is_some_and(|c| c != 0) && err.contains("notes.txt"), "{err}");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep");
    // A directory, new or existing, is what --out names.
    let out = d.join("policy_c");
    let (code, err) = export_c(&out);
    assert_eq!(code, Some(0), "{err}");
    assert!(out.join("flyonic_policy.h").is_file() && out.join("flyonic_policy.c").is_file());
}

#[test]
fn fly_refuses_special_trajectory_splits_and_page_files() {
    for (file, kind) in [
        ("trajectory.csv", Special::Fifo),
        ("trajectory.json", Special::Symlink),
        ("actions.svg", Special::Symlink),
        ("splits.csv", Special::Fifo),
        ("trajectory.html", Special::Symlink),
    ] {
        let d = scratch(&format!("fly-{file}"));
        let target = d.join(file);
        make(&target, kind);
        let (code, err) = flyonic(&[
            os(Path::new("fly")),
            "--controller".as_ref(),
            "hover".as_ref(),
            "--max-steps".as_ref(),
            "5".as_ref(),
            "--html".as_ref(),
            "--out".as_ref(),
            os(&d),
        ]);
        assert_refused(code, &err, &target, kind);
    }
}

#[test]
fn view_refuses_a_device_a_symlink_and_a_fifo() {
    refuses_a_device_a_symlink_and_a_fifo("view", "html", &["view", FLIGHT]);
}

#[test]
fn plan_and_robustness_refuse_special_outputs() {
    let d = scratch("plan");
    let svg = d.join("plan.svg");
    make(&svg, Special::Symlink);
    let (code, err) = flyonic(&[os(Path::new("plan")), "office".as_ref(), "--out".as_ref(), os(&d)]);
    assert_refused(code, &err, &svg, Special::Symlink);
    let d = scratch("robustness");
    let csv = d.join("mass.csv");
    make(&csv, Special::Fifo);
    let (code, err) = flyonic(&[
        os(Path::new("eval")),
        os(Path::new(POLICY)),
        "--episodes".as_ref(),
        "1".as_ref(),
        "--robustness".as_ref(),
        "mass=1:1:1".as_ref(),
        "--robustness-out".as_ref(),
        os(&d.join("mass")),
    ]);
    assert_refused(code, &err, &csv, Special::Fifo);
}

#[test]
fn train_refuses_special_files_in_its_run_directory() {
    for (file, kind) in [
        ("train.csv", Special::Symlink),
        ("eval.csv", Special::Fifo),
        (".lock", Special::Symlink),
        ("config.toml", Special::Symlink),
    ] {
        let d = scratch(&format!("train-{file}"));
        let cfg = d.join("run.toml");
        std::fs::write(
            &cfg,
            "seed = 7\nthreads = 1\n[env]\nenv = \"point_mass\"\n[policy]\nhidden = [8]\n[ppo]\nnum_envs = 4\n\
             rollout_steps = 16\n[train]\ntotal_steps = 16\n[eval]\nevery = 0\n",
        )
        .unwrap();
        let out = d.join("run");
        let target = out.join(file);
        make(&target, kind);
        let (code, err) = flyonic(&[os(Path::new("train")), os(&cfg), "--out".as_ref(), os(&out)]);
        assert_refused(code, &err, &target, kind);
    }
}
