//! The shipped held-out course sets (configs/courses/) are what `flyonic courses` writes from their
//! fixed seeds, and `flyonic eval --trajectories` flies every course of one once.

use flyonic::eval::course_sets::{office_like, to_json, Split, PER_FAMILY};
use std::path::Path;
use std::process::Command;

fn shipped(split: &str) -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("configs/courses/office_like_{split}.json"));
    std::fs::read_to_string(p).unwrap()
}

#[test]
fn the_shipped_sets_are_the_commands_output_for_their_seeds() {
    for (name, split) in [("validation", Split::Validation), ("test", Split::Test)] {
        let made = to_json(&office_like(split.seed(), PER_FAMILY).unwrap());
        assert!(made == shipped(name), "configs/courses/office_like_{name}.json differs from `flyonic courses office-like --split {name}`");
        let out = Command::new(env!("CARGO_BIN_EXE_flyonic"))
            .args(["courses", "office-like", "--split", name])
            .output()
            .unwrap();
        assert!(out.status.success());
        assert_eq!(String::from_utf8(out.stdout).unwrap(), made);
    }
    assert_ne!(shipped("validation"), shipped("test"));
}

#[test]
fn eval_flies_each_held_out_course_once() {
    let out = Command::new(env!("CARGO_BIN_EXE_flyonic"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "eval",
            "--controller",
            "pid",
            "--env",
            "office",
            "--trajectories",
            "configs/courses/office_like_test.json",
            "--json",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["episodes"], 200, "{v}");
}
