//! Environment throughput (not a test: run it by hand, numbers go to `docs/performance.md`):
//!
//! ```text
//! cargo test --release --test suite env_bench -- --ignored --nocapture
//! ```
//! (`flyonic bench` prints the same measurements.) No timing is asserted.

#[test]
#[ignore = "benchmark; run by hand with --release --ignored --nocapture"]
fn env_steps_per_second() {
    let steps = std::env::var("FLYONIC_BENCH_STEPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20_000_000u64);
    for (label, t) in flyonic::env::throughput::standard(steps).unwrap() {
        println!(
            "{label}  {:>12.0} steps/s  ({} steps in {:.3} s)",
            t.per_second(),
            t.steps,
            t.seconds
        );
    }
}

#[test]
#[ignore = "benchmark; run by hand with --release --ignored --nocapture"]
fn env_single_only() {
    // Interleaved, best of 5: the physics alone (crazyflie_model + rigid_body_simple) and the
    // whole single-env step, so that the env's own share can be read off on a busy machine.
    let cfg = flyonic::env::EnvConfig::quadrotor3d();
    let (mut best_p, mut best_e) = (0.0f64, 0.0f64);
    for _ in 0..5 {
        best_p = best_p.max(
            flyonic::sim::throughput::crazyflie_physics(
                5_000_000,
                flyonic::sim::integrate::RotationCoefficients::Series,
            )
            .per_second(),
        );
        best_e = best_e.max(
            flyonic::env::throughput::quadrotor3d_single(&cfg, 5_000_000)
                .unwrap()
                .per_second(),
        );
    }
    println!("physics only {best_p:>12.0} steps/s ({:.1} ns)", 1e9 / best_p);
    println!("single env   {best_e:>12.0} steps/s ({:.1} ns)", 1e9 / best_e);
}

#[test]
#[ignore = "benchmark; run by hand with --release --ignored --nocapture"]
fn env_vec_only() {
    let cfg = flyonic::env::EnvConfig::quadrotor3d();
    let threads: usize = std::env::var("FLYONIC_BENCH_THREADS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let sizes: Vec<usize> = std::env::var("FLYONIC_BENCH_ENVS")
        .ok()
        .map(|s| s.split(',').filter_map(|x| x.parse().ok()).collect())
        .unwrap_or(vec![1, 8, 64]);
    for n in sizes {
        if n < threads {
            continue;
        }
        let mut best = 0.0f64;
        for _ in 0..3 {
            let t =
                flyonic::env::throughput::quadrotor3d_vec(&cfg, n, threads, 8_000_000 / n as u64).unwrap();
            best = best.max(t.per_second());
        }
        println!(
            "vec env {n} envs x {threads} threads {best:>12.0} steps/s ({:.1} ns)",
            1e9 / best
        );
    }
}

#[test]
#[ignore = "benchmark; run by hand with --release --ignored --nocapture"]
fn env_optional_dynamics() {
    // Interleaved, best of 5 and median: the single-env step of the default config, with each
    // optional-dynamics table alone, and with all of them (docs/environments.md).
    use flyonic::env::EnvConfig;
    let all = "[randomize]\nmass = { uniform = [0.8, 1.2] }\ninertia = { uniform = [0.9, 1.1] }\n\
               thrust = { uniform = [0.9, 1.1] }\narm = { uniform = [0.95, 1.05] }\n\
               rotor_torque = { uniform = [0.9, 1.1] }\nrotation_damping = { uniform = [0.5, 2.0] }\n\
               gravity = { normal = [1.0, 0.01] }\n\
               [noise]\nposition = 0.01\nvelocity = 0.01\nattitude = 0.01\nrate = 0.01\naction = 0.01\n\
               [motor]\n[delay]\nsteps = 1\n";
    let configs = [
        ("default (all off)", String::new()),
        (
            "[randomize] all 7",
            all.split("[noise]").next().unwrap().to_string(),
        ),
        (
            "[noise] all 5",
            format!(
                "[noise]{}",
                all.split("[noise]")
                    .nth(1)
                    .unwrap()
                    .split("[motor]")
                    .next()
                    .unwrap()
            ),
        ),
        ("[motor]", "[motor]\n".to_string()),
        ("[delay] 1 step", "[delay]\nsteps = 1\n".to_string()),
        ("everything on", all.to_string()),
    ];
    let configs: Vec<(&str, EnvConfig)> = configs
        .iter()
        .map(|(l, t)| {
            (
                *l,
                EnvConfig::from_toml_str(&format!("env = \"quadrotor3d\"\n{t}"), "bench").unwrap(),
            )
        })
        .collect();
    let mut rates = vec![Vec::new(); configs.len()];
    for _ in 0..5 {
        for (k, (_, c)) in configs.iter().enumerate() {
            rates[k].push(
                flyonic::env::throughput::quadrotor3d_single(c, 4_000_000)
                    .unwrap()
                    .per_second(),
            );
        }
    }
    for ((label, _), r) in configs.iter().zip(&mut rates) {
        r.sort_by(f64::total_cmp);
        println!(
            "{label:<20} best {:>6.2} M steps/s ({:>5.1} ns/step), median {:>6.2} M",
            r[4] / 1e6,
            1e9 / r[4],
            r[2] / 1e6
        );
    }
}
