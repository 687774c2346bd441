#!/usr/bin/env bash
# Every number of results/baselines/README.md: `flyonic eval` of the PID presets and the learned
# policies on the same courses (200 episodes, seed 777, 8 envs), one JSON line each into
# results/baselines/evals.jsonl. A few minutes on two cores.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release --quiet
bin=target/release/flyonic
dir=results/baselines
common=(--episodes 200 --seed 777 --json)
: > $dir/evals.jsonl
row() { # LABEL ENV ARGS...
  local label=$1 env=$2
  shift 2
  echo "{\"label\":\"$label\",\"env\":\"$env\",\"result\":$("$bin" eval "$@" --env "$env" "${common[@]}")}" >> $dir/evals.jsonl
}
for env in office $dir/envs/office_dt0001.toml $dir/envs/quadrotor3d_off_path_1.toml \
    $dir/envs/quadrotor3d_off_path_1_dt0001.toml $dir/envs/quadrotor3d_slow.toml; do
  for c in pid pid-notebook pid-tuned; do row "$c" "$env" --controller "$c"; done
done
slow_policy=results/quadrotor3d_slow_improved/checkpoint.safetensors
office_min_time=results/office_fast_min_time_stage6/checkpoint.safetensors
fast_min_time=results/quadrotor3d_fast_min_time_stage8/checkpoint.safetensors
for d in "" --deterministic; do
  row "office_fast_min_time_stage6 $d" office $office_min_time $d
  row "quadrotor3d_fast_min_time_stage8 $d" quadrotor3d $fast_min_time $d      # its own config: off-path 1 m
  row "quadrotor3d_fast_min_time_stage8 $d" $dir/envs/quadrotor3d_fast_straight.toml $fast_min_time $d
  row "quadrotor3d_slow_improved $d" quadrotor3d $slow_policy $d          # its own config: off-path 1 m
  row "quadrotor3d_slow_improved $d" $dir/envs/quadrotor3d_slow.toml $slow_policy $d
done
cat $dir/evals.jsonl
