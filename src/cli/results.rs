//! `flyonic results` (the results tables of README.md and results/README.md, generated from
//! results/index.toml) and `flyonic reproduce NAME` (train an index entry's recipe, evaluate it as
//! the shipped result was, print both).

use clap::{Args, Parser};
use flyonic::io::write_atomic;
use flyonic::{Error, Result};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The index of shipped results, relative to the repository root.
const INDEX: &str = "results/index.toml";
/// The line before a generated table.
const BEGIN: &str =
    "<!-- generated from results/index.toml by `flyonic results --write`; do not edit by hand -->";
/// The line after it.
const END: &str = "<!-- end of the generated table -->";

#[derive(Args)]
#[command(after_help = "\
Examples:
  flyonic results            # fails (status 1) when README.md or results/README.md differ from the index,
                             # or an entry's metrics from the file it names
  flyonic results --write    # rewrites their generated tables from results/index.toml")]
pub struct ResultsArgs {
    /// Rewrite the generated tables instead of checking them (the metrics are checked either way).
    #[arg(long)]
    write: bool,
    /// The repository root (holds README.md and results/).
    #[arg(long, value_name = "DIR", default_value = ".")]
    root: PathBuf,
}

#[derive(Args)]
#[command(after_help = "\
Examples:
  flyonic reproduce quadrotor3d_slow                 # the recipe, from scratch, into runs/reproduce/quadrotor3d_slow
  flyonic reproduce vtol2d_curriculum --seed 2       # another seed
  flyonic reproduce point_mass --steps 640 --out runs/point_mass_check

Runs `flyonic train RECIPE --out DIR` with the entry's seed, then `flyonic eval` of the final
checkpoint with the entry's evaluation flags, and prints the shipped row of results/index.toml
beside it. A result made by a chain is trained with the recipe that is to replace it (its
made_by says so), so its numbers need not match the shipped ones.")]
pub struct ReproduceArgs {
    /// The result's name in results/index.toml.
    #[arg(value_name = "NAME")]
    name: String,
    /// The seed (default: the entry's first seed).
    #[arg(long, value_name = "S")]
    seed: Option<u64>,
    /// Output directory (default: runs/reproduce/NAME).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Override train.total_steps (for a short test of the command).
    #[arg(long, value_name = "N")]
    steps: Option<u64>,
    /// The repository root (holds results/index.toml and configs/).
    #[arg(long, value_name = "DIR", default_value = ".")]
    root: PathBuf,
}

/// results/index.toml.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Index {
    result: Vec<Entry>,
}

/// One `[[result]]` of the index (its header comment describes the fields).
#[derive(Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    name: String,
    what: String,
    recipe: String,
    dir: String,
    made_by: String,
    seeds: Vec<u64>,
    command: String,
    wall_time: String,
    machine: String,
    source: String,
    step: Option<u64>,
    label: Option<String>,
    env: Option<String>,
    protocol: String,
    eval_args: Vec<String>,
    check: Option<String>,
    success: f64,
    velocity: Option<f64>,
    time: Option<f64>,
    /// The recipe's runs with other seeds (the spread of the result), each evaluated as the
    /// shipped run was: its `source` file under its own `dir`.
    #[serde(default)]
    seed_runs: Vec<SeedRun>,
}

/// Another seed of an entry's recipe (`[[result.seed_runs]]`).
#[derive(Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct SeedRun {
    seed: u64,
    dir: String,
    success: f64,
    velocity: Option<f64>,
    time: Option<f64>,
}

impl Entry {
    /// Every run of the entry as `(seed, dir, metrics)`: the shipped one first, then `seed_runs`.
    fn runs(&self) -> Vec<(u64, &str, [Option<f64>; 3])> {
        let mut out = vec![(
            self.seeds.first().copied().unwrap_or(0),
            self.dir.as_str(),
            [Some(self.success), self.velocity, self.time],
        )];
        out.extend(
            self.seed_runs
                .iter()
                .map(|r| (r.seed, r.dir.as_str(), [Some(r.success), r.velocity, r.time])),
        );
        out
    }

    /// "N seeds: mean (min–max)" of the success rate and the velocity, or "—" with one run.
    fn spread(&self) -> String {
        let runs = self.runs();
        if runs.len() < 2 {
            return "—".into();
        }
        let stat = |k: usize| {
            let v: Vec<f64> = runs.iter().filter_map(|r| r.2[k]).collect();
            let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
            let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
            (mean, lo, hi, v.len())
        };
        let (s, s0, s1, _) = stat(0);
        let (v, v0, v1, nv) = stat(1);
        let seeds: Vec<String> = runs.iter().map(|r| r.0.to_string()).collect();
        let mut out = format!(
            "seeds {}: {:.1} % ({:.1}–{:.1})",
            seeds.join(", "),
            100.0 * s,
            100.0 * s0,
            100.0 * s1
        );
        if nv > 0 {
            out += &format!(", {v:.2} m/s ({v0:.2}–{v1:.2})");
        }
        out
    }
}

fn read_index(root: &Path) -> Result<Index> {
    let path = root.join(INDEX);
    let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
    let index: Index = toml::from_str(&text).map_err(|e| Error::Parse {
        path: path.clone(),
        message: e.to_string(),
    })?;
    for (k, e) in index.result.iter().enumerate() {
        if index.result[..k].iter().any(|o| o.name == e.name) {
            return Err(Error::invalid(
                format!("result[{k}].name (in {})", path.display()),
                &e.name,
                "must be unique",
            ));
        }
    }
    Ok(index)
}

/// The metrics (success, velocity, time) recorded in an entry's own file: a JSON object of
/// `flyonic eval --json`, the `step` row of an `eval.csv`, or the `label` and `env` line of a JSON
/// lines file whose `result` is such an object.
fn recorded(root: &Path, e: &Entry) -> Result<[Option<f64>; 3]> {
    let path = root.join("results").join(&e.dir).join(&e.source);
    let text = std::fs::read_to_string(&path).map_err(|err| Error::io(&path, err))?;
    let bad = |message: String| Error::Parse {
        path: path.clone(),
        message,
    };
    let from_json = |o: &serde_json::Value| {
        ["success_rate", "avg_velocity", "avg_completion_time"].map(|k| o[k].as_f64())
    };
    if e.source.ends_with(".csv") {
        let step = e
            .step
            .ok_or_else(|| bad(format!("{}: a CSV source needs `step`", e.name)))?;
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
        let col = |name: &str| {
            header
                .iter()
                .position(|h| *h == name)
                .ok_or_else(|| bad(format!("no column {name}")))
        };
        let cols = [
            col("step")?,
            col("success_rate")?,
            col("avg_velocity")?,
            col("avg_completion_time")?,
        ];
        let row = lines
            .map(|l| l.split(',').collect::<Vec<&str>>())
            .find(|r| r.get(cols[0]).and_then(|c| c.parse::<u64>().ok()) == Some(step))
            .ok_or_else(|| bad(format!("no row at step {step}")))?;
        let cell = |c: usize| {
            row.get(c)
                .and_then(|v| v.parse::<f64>().ok())
                .filter(|v| v.is_finite())
        };
        return Ok([cell(cols[1]), cell(cols[2]), cell(cols[3])]);
    }
    if e.source.ends_with(".jsonl") {
        let line = text
            .lines()
            .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
            .find(|j| j["label"].as_str() == e.label.as_deref() && j["env"].as_str() == e.env.as_deref())
            .ok_or_else(|| bad(format!("no line with label {:?} and env {:?}", e.label, e.env)))?;
        return Ok(from_json(&line["result"]));
    }
    let o: serde_json::Value = serde_json::from_str(&text).map_err(|err| bad(err.to_string()))?;
    Ok(from_json(&o))
}

/// Every entry's metrics are those of its own file, and the file it names for `results_reproduce`
/// exists.
fn verify(root: &Path, index: &Index) -> Result<()> {
    for (k, e) in index.result.iter().enumerate() {
        let field = |f: &str| format!("result[{k}].{f} ({}, in {INDEX})", e.name);
        for (j, (_, dir, written)) in e.runs().into_iter().enumerate() {
            let got = recorded(
                root,
                &Entry {
                    dir: dir.to_string(),
                    seed_runs: Vec::new(),
                    ..e.clone()
                },
            )?;
            for ((name, g), w) in ["success", "velocity", "time"].iter().zip(got).zip(written) {
                if g != w {
                    let at = if j == 0 {
                        field(name)
                    } else {
                        field(&format!("seed_runs[{}].{name}", j - 1))
                    };
                    return Err(Error::invalid(
                        at,
                        format!("{w:?}"),
                        format!("results/{dir}/{} records {g:?}", e.source),
                    ));
                }
            }
        }
        if let Some(check) = &e.check {
            let p = root.join("results").join(&e.dir).join(check);
            if !p.is_file() {
                return Err(Error::invalid(
                    field("check"),
                    check,
                    format!("{} is not a file", p.display()),
                ));
            }
        }
    }
    Ok(())
}

fn percent(x: f64) -> String {
    format!("{:.1} %", 100.0 * x)
}

fn or_dash(x: Option<f64>, digits: usize, unit: &str) -> String {
    x.map_or("—".into(), |v| format!("{v:.digits$} {unit}"))
}

/// The README's table: one row per result, with links relative to the repository root.
fn readme_table(index: &Index) -> String {
    let mut s = String::from(
        "| result | what | success | avg velocity | avg time | evaluation | over seeds: mean (min–max) | made by |\n|---|---|---|---|---|---|---|---|\n",
    );
    for e in &index.result {
        s += &format!(
            "| [`{}`](results/{}/) | {} | {} | {} | {} | {} | {} | {} |\n",
            e.name,
            e.dir,
            e.what,
            percent(e.success),
            or_dash(e.velocity, 2, "m/s"),
            or_dash(e.time, 3, "s"),
            e.protocol,
            e.spread(),
            e.made_by
        );
    }
    s
}

/// results/README.md's table: every field of the index but its file pointers.
fn results_table(index: &Index) -> String {
    let mut s = String::from(
        "| result | directory | recipe | made by | seeds | success | avg velocity | avg time | over seeds: mean (min–max) | evaluation (file) | command | wall time, machine |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for e in &index.result {
        let seeds: Vec<String> = e.seeds.iter().map(u64::to_string).collect();
        let recipe = if e.recipe.is_empty() {
            "—".to_string()
        } else {
            format!("`{}`", e.recipe)
        };
        let step = e.step.map_or(String::new(), |s| format!(", step {s}"));
        s += &format!(
            "| `{}`: {} | [`{}/`]({}/) | {} | {} | {} | {} | {} | {} | {} | {} (`{}`{}) | `{}` | {}, {} |\n",
            e.name,
            e.what,
            e.dir,
            e.dir,
            recipe,
            e.made_by,
            if seeds.is_empty() {
                "—".into()
            } else {
                seeds.join(", ")
            },
            percent(e.success),
            or_dash(e.velocity, 2, "m/s"),
            or_dash(e.time, 3, "s"),
            e.spread(),
            e.protocol,
            e.source,
            step,
            e.command,
            e.wall_time,
            e.machine
        );
    }
    s
}

/// `text` with the part between the [`BEGIN`] and [`END`] lines replaced by `table`.
fn with_table(text: &str, table: &str, path: &Path) -> Result<String> {
    let missing = || Error::Parse {
        path: path.to_path_buf(),
        message: format!("no generated table: expected a line `{BEGIN}` and later a line `{END}`"),
    };
    let start = text.find(BEGIN).ok_or_else(missing)? + BEGIN.len();
    let end = start + text[start..].find(END).ok_or_else(missing)?;
    Ok(format!("{}\n{table}{}", &text[..start], &text[end..]))
}

pub fn run(args: ResultsArgs) -> Result<ExitCode> {
    let index = read_index(&args.root)?;
    verify(&args.root, &index)?;
    let mut stale = Vec::new();
    for (file, table) in [
        ("README.md", readme_table(&index)),
        ("results/README.md", results_table(&index)),
    ] {
        let path = args.root.join(file);
        let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
        let want = with_table(&text, &table, &path)?;
        if want != text {
            if args.write {
                write_atomic(&path, want.as_bytes())?;
                println!("wrote {}", path.display());
            } else {
                stale.push(file);
            }
        }
    }
    if stale.is_empty() {
        return Ok(ExitCode::SUCCESS);
    }
    eprintln!(
        "{} differ from {INDEX}: run `flyonic results --write`",
        stale.join(" and ")
    );
    Ok(ExitCode::FAILURE)
}

pub fn reproduce(args: ReproduceArgs) -> Result<ExitCode> {
    let index = read_index(&args.root)?;
    let Some(e) = index.result.iter().find(|e| e.name == args.name) else {
        let names: Vec<&str> = index.result.iter().map(|e| e.name.as_str()).collect();
        return Err(Error::invalid(
            "NAME",
            &args.name,
            format!("not in {INDEX}; one of {}", names.join(", ")),
        ));
    };
    if e.recipe.is_empty() {
        return Err(Error::invalid(
            "NAME",
            &args.name,
            format!("has no recipe to train; it was made by `{}`", e.command),
        ));
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("runs/reproduce").join(&e.name));
    let mut train: Vec<String> = vec![
        "train".into(),
        args.root.join(&e.recipe).to_string_lossy().into_owned(),
        "--out".into(),
        out.to_string_lossy().into_owned(),
    ];
    if let Some(s) = args.seed.or(e.seeds.first().copied()) {
        train.extend(["--seed".into(), s.to_string()]);
    }
    if let Some(n) = args.steps {
        train.extend(["--steps".into(), n.to_string()]);
    }
    let code = super::train::run(parse::<TrainCommand>(&train)?.args)?;
    if code != ExitCode::SUCCESS {
        return Ok(code);
    }
    let mut eval: Vec<String> = vec![
        "eval".into(),
        out.join("checkpoint.safetensors").to_string_lossy().into_owned(),
    ];
    eval.extend(e.eval_args.iter().cloned());
    println!("reproduced ({}):", out.display());
    super::eval::run(parse::<EvalCommand>(&eval)?.args)?;
    println!(
        "shipped ({INDEX}, {}: results/{}/{}): success {}, avg velocity {}, avg time {}, {}; made by {}",
        e.name,
        e.dir,
        e.source,
        percent(e.success),
        or_dash(e.velocity, 2, "m/s"),
        or_dash(e.time, 3, "s"),
        e.protocol,
        e.made_by
    );
    Ok(ExitCode::SUCCESS)
}

#[derive(Parser)]
struct TrainCommand {
    #[command(flatten)]
    args: super::train::TrainArgs,
}

#[derive(Parser)]
struct EvalCommand {
    #[command(flatten)]
    args: super::eval::EvalArgs,
}

/// Parse a subcommand's arguments (`words[0]` is its name) as its own parser would.
fn parse<P: Parser>(words: &[String]) -> Result<P> {
    P::try_parse_from(words).map_err(|e| Error::Other(format!("{}: {e}", words.join(" "))))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_is_replaced_between_its_markers_and_a_file_without_them_is_an_error() {
        let p = Path::new("R.md");
        let text = format!("intro\n{BEGIN}\nold\n{END}\nafter\n");
        assert_eq!(
            with_table(&text, "new\n", p).unwrap(),
            format!("intro\n{BEGIN}\nnew\n{END}\nafter\n")
        );
        let e = with_table("no table\n", "x", p).unwrap_err().to_string();
        assert!(e.contains("R.md") && e.contains("generated table"), "{e}");
    }

    #[test]
    fn numbers_are_rounded_for_the_table() {
        assert_eq!(percent(0.985), "98.5 %");
        assert_eq!(or_dash(Some(2.520643879125715), 2, "m/s"), "2.52 m/s");
        assert_eq!(or_dash(None, 3, "s"), "—");
    }
}
