//! A forged checkpoint cannot inject code into what flyonic writes from it. The checksum is
//! unkeyed (src/checkpoint/, module docs), so anyone can edit a checkpoint and
//! recompute it; the test does exactly that with its own FNV-1a (written from the module docs,
//! not taken from the crate) and a payload that closes a C comment, declares a constructor,
//! opens a string, breaks the line and closes an HTML script:
//!
//! * an `env_kind` outside the allow-list is refused at load, naming the field and the kinds;
//! * with every other string of the file and the checkpoint's own file name holding the payload
//!   (less its `/`, which no file name holds), and with the payload itself as the `origin` of
//!   the library's exporters, `flyonic export --format c` gives C that gcc compiles with
//!   `-Werror` and whose code, once the preprocessor has dropped the comments, holds no trace of
//!   the payload; the ONNX model parses (tests/suite/export_onnx.rs's reader) and its doc string
//!   holds no control character, `*/` or `</script>`;
//!   `flyonic fly --html` writes JSON that parses back to the payload and a page whose only
//!   `</script>` are its own;
//! * a curriculum phase name in the run bookkeeping other than the config's (it would go into
//!   every train.csv and eval.csv row) is refused on resume.

use flyonic::checkpoint::load_policy;
use flyonic::config::TrainConfig;
use flyonic::export::{c, onnx, ExportedPolicy};
use flyonic::train::{train, Silent, TrainOptions};
use safetensors::SafeTensors;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The shipped checkpoint the forgeries start from (a small 2D policy).
const ORIGINAL: &str = "tests/data/vtol2d_slow_improved.safetensors";

/// Closes a C comment, declares a constructor, opens a string, breaks the line, ends a line with
/// a backslash (a line splice), spells one with a trigraph and closes a script.
const PAYLOAD: &str =
    "*/ __attribute__((constructor)) static void injected(void) { } /* \"\n\\\n??/\n</script><!--";

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flyonic-forged-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// 64-bit FNV-1a of length-prefixed fields, as the checkpoint module documents it.
struct Fnv(u64);

impl Fnv {
    fn raw(&mut self, b: &[u8]) {
        for &x in b {
            self.0 = (self.0 ^ x as u64).wrapping_mul(0x100_0000_01b3);
        }
    }
    fn field(&mut self, b: &[u8]) {
        self.raw(&(b.len() as u64).to_le_bytes());
        self.raw(b);
    }
}

/// Copy the checkpoint `src` to `dst` with its `flyonic` JSON and plain metadata edited, and the
/// checksum recomputed over the tensors (name order) and the other metadata entries (key order).
fn forge_from(
    src: &Path,
    dst: &Path,
    edit: impl FnOnce(&mut serde_json::Value, &mut HashMap<String, String>),
) {
    let bytes = std::fs::read(src).unwrap();
    let (_, md) = SafeTensors::read_metadata(&bytes).unwrap();
    let mut plain = md.metadata().clone().unwrap();
    let mut meta: serde_json::Value = serde_json::from_str(&plain["flyonic"]).unwrap();
    edit(&mut meta, &mut plain);
    plain.insert("flyonic".into(), meta.to_string());
    let st = SafeTensors::deserialize(&bytes).unwrap();
    let mut tensors = st.tensors();
    tensors.sort_by(|a, b| a.0.cmp(&b.0));
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    for (name, t) in &tensors {
        h.field(name.as_bytes());
        h.field(format!("{:?}", t.dtype()).as_bytes());
        h.raw(&(t.shape().len() as u64).to_le_bytes());
        for &d in t.shape() {
            h.raw(&(d as u64).to_le_bytes());
        }
        h.field(t.data());
    }
    let mut keys: Vec<_> = plain.iter().filter(|(k, _)| *k != "checksum").collect();
    keys.sort();
    for (k, v) in keys {
        h.field(k.as_bytes());
        h.field(v.as_bytes());
    }
    plain.insert("checksum".into(), format!("fnv1a64:{:016x}", h.0));
    std::fs::write(dst, safetensors::serialize(tensors, Some(plain)).unwrap()).unwrap();
}

/// [`forge_from`] of `ORIGINAL`.
fn forge(dst: &Path, edit: impl FnOnce(&mut serde_json::Value, &mut HashMap<String, String>)) {
    forge_from(&Path::new(env!("CARGO_MANIFEST_DIR")).join(ORIGINAL), dst, edit);
}

/// Every free-text string of the file holds the payload; `env_kind` keeps its allowed value.
fn forge_free_text(dst: &Path) {
    forge(dst, |meta, plain| {
        meta["flyonic_version"] = PAYLOAD.into();
        let comment: String = PAYLOAD.lines().map(|l| format!("# {l}\n")).collect();
        let toml = format!("{comment}{}", meta["config_toml"].as_str().unwrap());
        meta["config_toml"] = toml.into();
        for key in ["env", "step", "format"] {
            plain.insert(key.into(), PAYLOAD.into());
        }
    });
}

/// The forged checkpoint's path in `dir`: its file name holds the payload (less `/`).
fn forged_path(dir: &Path) -> PathBuf {
    dir.join(format!("forged {}.safetensors", PAYLOAD.replace('/', "")))
}

/// The C export in `dir` compiles with `-Werror`, and the code left after the preprocessor has
/// removed the comments holds no trace of the payload.
fn check_c(dir: &Path) {
    let cc = std::env::var("CC").unwrap_or_else(|_| "gcc".into());
    for file in [c::HEADER, c::SOURCE] {
        let path = dir.join(file);
        let code = Command::new(&cc)
            .args(["-std=c99", "-fpreprocessed", "-E", "-P"])
            .arg(&path)
            .output()
            .unwrap();
        assert!(code.status.success(), "{}", String::from_utf8_lossy(&code.stderr));
        let code = String::from_utf8_lossy(&code.stdout);
        for trace in ["injected", "constructor", "script", "??"] {
            assert!(
                !code.contains(trace),
                "{file}: `{trace}` outside a comment:\n{code}"
            );
        }
    }
    let compiled = Command::new(&cc)
        .args(["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-c", "-o"])
        .arg(dir.join("policy.o"))
        .arg(dir.join(c::SOURCE))
        .output()
        .unwrap();
    assert!(
        compiled.status.success(),
        "{}",
        String::from_utf8_lossy(&compiled.stderr)
    );
}

/// The ONNX doc string of `model` (GraphProto field 10), after checking the whole model.
fn onnx_doc(p: &ExportedPolicy, model: &[u8]) -> String {
    use crate::export_onnx::{check, one, text};
    check(p, model);
    let doc = text(one(one(model, 7), 10));
    assert!(!doc.chars().any(char::is_control), "{doc:?}");
    assert!(!doc.contains("</script>") && !doc.contains("*/"), "{doc:?}");
    doc
}

fn flyonic(args: &[&std::ffi::OsStr]) -> (Option<i32>, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_flyonic"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn an_env_kind_outside_the_allow_list_is_refused_at_load() {
    let d = scratch("kind");
    let ck = d.join("checkpoint.safetensors");
    forge(&ck, |meta, _| meta["env_kind"] = PAYLOAD.into());
    let e = load_policy(&ck)
        .err()
        .expect("a forged env_kind must be refused")
        .to_string();
    assert!(
        e.contains("env_kind") && e.contains("quadrotor3d") && e.contains("point_mass"),
        "{e}"
    );
    let out = d.join("c");
    let (code, _, err) = flyonic(&[
        "export".as_ref(),
        ck.as_os_str(),
        "--format".as_ref(),
        "c".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert_ne!(code, Some(0));
    assert!(err.contains("env_kind"), "{err}");
    assert!(!out.exists(), "nothing is written");
}

#[test]
fn exported_c_of_a_forged_checkpoint_compiles_without_the_payload() {
    let d = scratch("c");
    let ck = forged_path(&d);
    forge_free_text(&ck);
    // The forgery is a valid checkpoint: it loads and acts as the original.
    let original = load_policy(&Path::new(env!("CARGO_MANIFEST_DIR")).join(ORIGINAL)).unwrap();
    let p = ExportedPolicy::from_policy(&load_policy(&ck).unwrap().policy);
    assert_eq!(p, ExportedPolicy::from_policy(&original.policy));
    let out = d.join("cli");
    let (code, _, err) = flyonic(&[
        "export".as_ref(),
        ck.as_os_str(),
        "--format".as_ref(),
        "c".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(code, Some(0), "{err}");
    check_c(&out);
    // The library's exporter, given the whole payload as the origin.
    let lib = d.join("lib");
    c::write(&p, &lib, PAYLOAD).unwrap();
    check_c(&lib);
}

#[test]
fn exported_onnx_of_a_forged_checkpoint_parses_with_a_plain_doc_string() {
    let d = scratch("onnx");
    let ck = forged_path(&d);
    forge_free_text(&ck);
    let out = d.join("policy.onnx");
    let (code, _, err) = flyonic(&[
        "export".as_ref(),
        ck.as_os_str(),
        "--format".as_ref(),
        "onnx".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(code, Some(0), "{err}");
    let p = ExportedPolicy::from_policy(&load_policy(&ck).unwrap().policy);
    let doc = onnx_doc(&p, &std::fs::read(&out).unwrap());
    assert!(doc.starts_with("flyonic policy from forged"), "{doc}");
    onnx_doc(&p, &onnx::model_bytes(&p, PAYLOAD));
}

#[test]
fn a_flight_of_a_forged_checkpoint_keeps_the_payload_as_data() {
    let d = scratch("fly");
    let ck = forged_path(&d);
    forge_free_text(&ck);
    let out = d.join("flight");
    let (code, _, err) = flyonic(&[
        "fly".as_ref(),
        "--controller".as_ref(),
        ck.as_os_str(),
        "--deterministic".as_ref(),
        "--max-steps".as_ref(),
        "20".as_ref(),
        "--html".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(code, Some(0), "{err}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("trajectory.json")).unwrap()).unwrap();
    let controller = json["controller"].as_str().unwrap();
    assert!(controller.contains(&PAYLOAD.replace('/', "")), "{controller}");
    let html = std::fs::read_to_string(out.join("trajectory.html")).unwrap();
    assert_eq!(
        html.matches("</script>").count(),
        2,
        "only the page's own two scripts close"
    );
    assert!(!html.contains("<!--"));
    let open = r#"<script id="scene" type="application/json">"#;
    let start = html.find(open).unwrap() + open.len();
    let len = html[start..].find("</script>").unwrap();
    let scene: serde_json::Value = serde_json::from_str(&html[start..start + len]).unwrap();
    let description = scene["flights"][0]["description"].as_str().unwrap();
    assert!(description.contains(&PAYLOAD.replace('/', "")), "{description}");
    let svg = std::fs::read_to_string(out.join("trajectory.svg")).unwrap();
    assert!(!svg.contains("</script>") && !svg.contains("<!--"));
}

#[test]
fn a_forged_curriculum_phase_name_is_refused_on_resume() {
    let d = scratch("curriculum");
    let mut cfg = TrainConfig::from_toml_str(
        r#"
seed = 7
threads = 1
[env]
env = "point_mass"
[policy]
hidden = [8]
[ppo]
num_envs = 4
rollout_steps = 16
[train]
total_steps = 32
checkpoint_every = 16
[eval]
every = 0
[[curriculum.phase]]
name = "a"
"#,
        Path::new("test.toml"),
    )
    .unwrap();
    let run = d.join("run");
    let opts = TrainOptions {
        out_dir: run.clone(),
        ..Default::default()
    };
    train(&cfg, &opts, &mut Silent).unwrap();
    let ck = run.join("checkpoint.safetensors");
    let good = d.join("good.safetensors");
    std::fs::copy(&ck, &good).unwrap();
    forge_from(&good, &ck, |meta, _| {
        meta["run"]["curriculum"]["name"] = PAYLOAD.into()
    });
    let before = std::fs::read(run.join("train.csv")).unwrap();
    cfg.train.total_steps = 64;
    let resume = TrainOptions { resume: true, ..opts };
    let e = train(&cfg, &resume, &mut Silent)
        .expect_err("a forged phase name must be refused")
        .to_string();
    assert!(e.contains("curriculum.name") && e.contains("\"a\""), "{e}");
    assert_eq!(std::fs::read(run.join("train.csv")).unwrap(), before);
}
