//! What both C-ABI tests need: where the built library is.

use std::path::{Path, PathBuf};
use std::time::SystemTime;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

/// The directory holding libflyonic.so: `FLYONIC_CAPI_LIB`'s if set, else the newer of the
/// `debug` and `release` libraries of the target directory this test was built into (so
/// `CARGO_TARGET_DIR` and `--target-dir` count; cargo does not build a cdylib for a test run:
/// `cargo build [--release] -p flyonic-capi` first, as CI does). A library older than a source
/// file it is built from is refused: the test would check old code.
pub fn lib_dir() -> PathBuf {
    let lib = match std::env::var_os("FLYONIC_CAPI_LIB") {
        Some(lib) => PathBuf::from(lib),
        None => {
            let target = target_dir();
            ["debug", "release"]
                .iter()
                .map(|p| target.join(p).join("libflyonic.so"))
                .filter_map(|l| Some((modified(&l)?, l)))
                .max()
                .map(|(_, l)| l)
                .unwrap_or_else(|| {
                    panic!(
                        "libflyonic.so is not built under {}: run `cargo build -p flyonic-capi` first",
                        target.display()
                    )
                })
        }
    };
    let built = modified(&lib).unwrap_or_else(|| panic!("{} does not exist", lib.display()));
    if let Some((changed, source)) = newest_source() {
        assert!(
            built >= changed,
            "{} is older than {}: rebuild it (`cargo build [--release] -p flyonic-capi`)",
            lib.display(),
            source.display()
        );
    }
    lib.parent().map(Path::to_path_buf).unwrap_or_default()
}

/// The target directory of this test binary (`<target>/<profile>/deps/<test>`).
fn target_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("the test binary's path");
    exe.ancestors()
        .nth(3)
        .map(Path::to_path_buf)
        .unwrap_or_else(|| Path::new(ROOT).join("target"))
}

fn modified(p: &Path) -> Option<SystemTime> {
    std::fs::metadata(p).and_then(|m| m.modified()).ok()
}

/// The most recently changed file the library is built from (the two crates' sources and manifests).
fn newest_source() -> Option<(SystemTime, PathBuf)> {
    fn files(dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
            let p = entry.path();
            if p.is_dir() {
                files(&p, out);
            } else {
                out.push(p);
            }
        }
    }
    let root = Path::new(ROOT);
    let mut all = vec![root.join("Cargo.toml"), root.join("capi/Cargo.toml")];
    for dir in ["src", "capi/src"] {
        files(&root.join(dir), &mut all);
    }
    all.into_iter().filter_map(|p| Some((modified(&p)?, p))).max()
}
