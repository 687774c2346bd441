//! Reading checks of the Julia harness (`julia/`), which cannot run where Julia is not installed;
//! `.ci/check-julia-syntax.sh` parses the files, these tests check what a parse cannot.

fn read(path: &str) -> String {
    std::fs::read_to_string(format!("{}/{path}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// The text of the Julia function `name` in `src`: from `function name(` to the first line that
/// is exactly `end` (top-level functions of the harness end at column 1).
fn julia_function<'a>(src: &'a str, name: &str) -> &'a str {
    let start = src
        .find(&format!("\nfunction {name}("))
        .unwrap_or_else(|| panic!("no function {name}"));
    let len = src[start..].find("\nend\n").expect("the function's end");
    &src[start..start + len]
}

/// The code of `body` without comments and string literals (whose text may name anything).
fn code_only(body: &str) -> String {
    body.lines()
        .map(|l| l.split('#').next().unwrap_or(""))
        .map(|l| {
            // Drop "..." literals (the harness has no escaped quotes in this function).
            l.split('"').step_by(2).collect::<Vec<_>>().join("\"\"")
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn load_flyonic_makes_the_checkout_path_absolute_before_using_it() {
    let src = read("julia/src/FlyonicHarness.jl");
    let body = code_only(julia_function(&src, "load_flyonic!"));
    let abs = body
        .find("root = abspath(dir)")
        .expect("load_flyonic! binds root = abspath(dir)");
    // After that line, the relative `dir` is used only in messages (string literals, removed
    // above), never for a file-system access or an include.
    let after = &body[abs + "root = abspath(dir)".len()..];
    let uses_dir = after
        .match_indices("dir")
        .filter(|(i, _)| {
            let before = after[..*i].chars().last().unwrap_or(' ');
            let next = after[i + 3..].chars().next().unwrap_or(' ');
            !(before.is_alphanumeric() || before == '_' || next.is_alphanumeric() || next == '_')
        })
        .count();
    assert_eq!(
        uses_dir, 0,
        "load_flyonic! uses the relative `dir` after abspath:\n{after}"
    );
    // Nothing before it touches the file system or includes.
    let before = &body[..abs];
    for call in ["include", "isdir(", "isfile(", "joinpath(", "git_commit("] {
        assert!(!before.contains(call), "{call} before abspath in load_flyonic!");
    }
    assert!(after.contains("joinpath(root, \"\")") || after.contains("joinpath(root,"));
    assert!(after.contains("git_commit(root)"));
}

#[test]
fn the_recording_examples_use_only_flags_record_jl_knows_and_keep_going_on_mixed_inputs() {
    let record = read("julia/record.jl");
    let parse_args = julia_function(&record, "parse_args");
    for doc in ["julia/README.md", "docs/parity.md"] {
        let text = read(doc);
        // Every command line of julia/record.jl, with its continuation lines.
        let joined = text.replace("\\\n", " ");
        let commands: Vec<&str> = joined
            .lines()
            .filter(|l| l.contains("julia/record.jl "))
            .collect();
        assert!(!commands.is_empty(), "{doc} shows no julia/record.jl command");
        for cmd in commands {
            let args = cmd.split("julia/record.jl").nth(1).unwrap();
            for flag in args.split_whitespace().filter(|w| w.starts_with("--")) {
                assert!(
                    parse_args.contains(&format!("arg == \"{flag}\"")),
                    "{doc}: {flag} in `{}` is not an option of record.jl",
                    cmd.trim()
                );
            }
            // validation/inputs/random.json mixes settings no single checkout has.
            if args.contains("validation/inputs/random.json") {
                assert!(
                    args.contains("--keep-going"),
                    "{doc}: `{}` needs --keep-going",
                    cmd.trim()
                );
            }
        }
    }
}

#[test]
fn the_harness_writes_non_finite_numbers_as_the_format_s_strings() {
    let src = read("julia/src/FlyonicHarness.jl");
    // Every evaluator's result goes through json_safe.
    let evaluate = julia_function(&src, "evaluate_case");
    assert!(evaluate.contains("return json_safe(EVALUATORS[fn](checkout(), case))"));
    let line = src
        .lines()
        .find(|l| l.starts_with("json_safe(x::AbstractFloat)"))
        .expect("json_safe for floats");
    // The spelling of the Rust reader (docs/cases.md, "Non-finite values").
    for s in ["\"NaN\"", "\"inf\"", "\"-inf\""] {
        assert!(line.contains(s), "{line}");
    }
    // record.jl treats "expected": null (JSON.jl: nothing) as missing.
    let record = read("julia/record.jl");
    assert!(
        record.contains("has_expected(case::AbstractDict) = get(case, \"expected\", nothing) !== nothing")
    );
    assert!(!record.contains("haskey(case, \"expected\")"));
}

/// The recording example that draws both gravity settings works with a checkout of either: with
/// `--only-comparable` record.jl leaves out the cases the harness calls `not comparable:` (the
/// message `require_gravity` and the other checks throw) and fails when it recorded nothing.
#[test]
fn record_jl_leaves_out_cases_the_checkout_cannot_evaluate_with_only_comparable() {
    let record = read("julia/record.jl");
    let harness = read("julia/src/FlyonicHarness.jl");
    assert!(julia_function(&harness, "require_gravity").contains("error(\"not comparable: "));
    assert!(julia_function(&record, "parse_args").contains("arg == \"--only-comparable\""));
    let main = julia_function(&record, "main");
    assert!(main.contains("occursin(\"not comparable:\", err.msg)"), "{main}");
    assert!(main.contains("!isempty(kept) ? 0 : 1"), "{main}");
    for doc in ["julia/README.md", "docs/parity.md"] {
        let text = read(doc).replace("\\\n", " ");
        let example = text
            .lines()
            .find(|l| l.contains("julia/record.jl both.json"))
            .unwrap_or_else(|| panic!("{doc}: no recording example of both.json"));
        assert!(example.contains("--only-comparable"), "{doc}: {example}");
        assert!(
            text.lines()
                .any(|l| l.contains("--write-inputs both.json") && l.contains("--gravity mixed")),
            "{doc}: both.json must draw both gravity settings"
        );
    }
}

/// The text of FlyonicRs.jl's function `name` whose first line starts with `head` (several methods
/// share a name): to the first line that is exactly `end`.
fn flyonic_rs_method<'a>(src: &'a str, head: &str) -> &'a str {
    let start = src
        .find(&format!("\nfunction {head}"))
        .unwrap_or_else(|| panic!("no function {head}"));
    let len = src[start..].find("\nend\n").expect("the function's end");
    &src[start..start + len]
}

/// FlyonicRs.jl: the constructor frees the handle when any query after `flyonic_env_create`
/// throws (both `bounds` calls included); without `seed` or `rng` each env draws its seed from
/// Julia's global RNG (not 0 for all); `FlyonicPolicy` is an `RLBase.AbstractPolicy` (so that
/// RLCore's `run(policy, env, stop, hook)` dispatches, `plan!` where it exists); `state(env)` is a
/// copy that the next step does not overwrite.
#[test]
fn flyonic_rs_frees_on_every_error_seeds_apart_and_is_an_rlbase_policy() {
    let src = read("julia/FlyonicRs/src/FlyonicRs.jl");
    let ctor = flyonic_rs_method(&src, "FlyonicEnv(config::AbstractString");
    let code = code_only(ctor);
    let (guarded, after) = code.split_once("catch").expect("a try/catch in the constructor");
    let guarded = guarded.split_once("try").expect("try").1;
    for call in [
        "flyonic_env_sizes",
        "bounds(handle, Int(ad[]), true)",
        "bounds(handle, Int(ad[]), false)",
    ] {
        assert!(guarded.contains(call), "{call} outside the try:\n{ctor}");
    }
    assert!(
        after.contains("flyonic_env_free") && after.contains("rethrow()"),
        "{ctor}"
    );
    assert!(!code.contains("UInt64(0)"), "every env seeded 0:\n{ctor}");
    assert!(
        code.contains("rand(something(rng, Random.default_rng()), UInt64)"),
        "{ctor}"
    );
    assert!(src.contains("mutable struct FlyonicPolicy <: RLBase.AbstractPolicy"));
    assert!(src.contains("RLBase.plan!(p::FlyonicPolicy, env::FlyonicEnv) = p(env)"));
    assert!(src.contains("RLBase.state(env::FlyonicEnv) = copy(getfield(env, :obs))"));
    assert!(src.contains("f === :state && return RLBase.state(env)"));
    // The package's tests (run with `Pkg.test`, where Julia and libflyonic exist) cover the same.
    let tests = read("julia/FlyonicRs/test/runtests.jl");
    for needle in ["AbstractPolicy", "state(env)", "seed", "bounds"] {
        assert!(tests.contains(needle), "runtests.jl lacks {needle}");
    }
}
