//! docs/parity.md documents every flag of `flyonic parity --help`.

/// The long flags (`--name`) of a clap help text: the first word of every option line.
fn flags_of_help(help: &str) -> Vec<String> {
    help.lines()
        .map(str::trim_start)
        .filter(|l| l.starts_with('-'))
        .flat_map(|l| l.split([' ', ',']).filter(|w| w.starts_with("--")).take(1))
        .map(|w| w.split('=').next().unwrap_or(w).to_string())
        .collect()
}

#[test]
fn every_parity_flag_is_in_docs_parity_md() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_flyonic"))
        .args(["parity", "--help"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let help = String::from_utf8(out.stdout).unwrap();
    let options = help.split("Options:").nth(1).expect("an Options: section");
    let options = options.split("Examples:").next().unwrap_or(options);
    let flags = flags_of_help(options);
    // The flags of src/cli/parity.rs at the time of writing, so that a parser bug cannot make the
    // test vacuous.
    for f in [
        "--flyonic",
        "--gravity",
        "--coefficients",
        "--upstream-sets",
        "--rollouts",
        "--help",
    ] {
        assert!(flags.iter().any(|g| g == f), "{f} not found in the help:\n{help}");
    }
    let docs = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/parity.md")).unwrap();
    let missing: Vec<&String> = flags
        .iter()
        .filter(|f| !docs.contains(&format!("`{f}")))
        .collect();
    assert!(
        missing.is_empty(),
        "docs/parity.md lacks {missing:?} of `flyonic parity --help`"
    );
}

fn parity_help() -> String {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_flyonic"))
        .args(["parity", "--help"])
        .output()
        .unwrap();
    String::from_utf8(out.stdout).unwrap()
}

/// The help text of one option: from its line to the next option line.
fn option_help<'a>(help: &'a str, flag: &str) -> &'a str {
    let start = help
        .find(&format!("      {flag}"))
        .unwrap_or_else(|| panic!("{flag} in {help}"));
    let rest = &help[start + flag.len() + 6..];
    let end = rest.find("\n  -").unwrap_or(rest.len());
    &rest[..end]
}

/// `--rollouts` also draws the PID rollouts; `--skip-unsupported` no longer calls `env_rollout`
/// unsupported (every function of the format is evaluated).
#[test]
fn the_rollouts_and_skip_unsupported_help_say_what_they_do() {
    let help = parity_help();
    let rollouts = option_help(&help, "--rollouts");
    assert!(
        rollouts.contains("env_rollout") && rollouts.contains("crazyflie_pid_rollout"),
        "{rollouts}"
    );
    let skip = option_help(&help, "--skip-unsupported");
    assert!(
        !skip.contains("(`env_rollout`)") && skip.contains("newer format"),
        "{skip}"
    );
}

/// The documented live-parity commands include the step-by-step rollouts and draw both gravity
/// settings, so that they compare something whichever `RigidBodies.jl` the checkout has.
#[test]
fn the_documented_parity_commands_include_the_rollouts_and_both_gravities() {
    for doc in ["docs/parity.md", "julia/README.md"] {
        let text = std::fs::read_to_string(format!("{}/{doc}", env!("CARGO_MANIFEST_DIR"))).unwrap();
        let joined = text.replace("\\\n", " ");
        let commands: Vec<&str> = joined
            .lines()
            .filter(|l| l.contains(" parity --flyonic "))
            .collect();
        assert!(!commands.is_empty(), "{doc} shows no `parity --flyonic` command");
        for c in commands {
            assert!(
                c.contains("--rollouts") && c.contains("--gravity mixed"),
                "{doc}: {c}"
            );
        }
    }
}
