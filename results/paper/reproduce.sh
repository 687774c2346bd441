#!/usr/bin/env bash
# The paper's curriculum with the faithful configs (configs/*.toml), run one phase after the other
# into results/paper/<phase>/. Only the step count (--steps), the start model (--init-from) and the
# output directory differ from the shipped configs; a test checks each run's config.toml for that.
#
# Restartable: a phase whose directory holds a checkpoint is continued with --resume, a finished
# phase returns at once. Run it in the background (hours on two cores):
#   nohup nice -n 19 bash results/paper/reproduce.sh > results/paper/reproduce.log 2>&1 &
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release --quiet
bin=target/release/flyonic
out=results/paper

# phase CONFIG STEPS [INIT_FROM]
phase() {
  local name=$1 steps=$2 init=${3:-}
  local dir=$out/$name args=(train "configs/$name.toml" --out "$out/$name" --steps "$steps")
  [ -n "$init" ] && args+=(--init-from "$init")
  [ -f "$dir/checkpoint.safetensors" ] && args+=(--resume)
  echo "== $name: ${args[*]} ($(date -u +%FT%TZ))"
  "$bin" "${args[@]}"
  echo "== $name done ($(date -u +%FT%TZ))"
}

phase vtol2d_slow 1500000
phase vtol2d_fast 1500000 $out/vtol2d_slow/checkpoints/step_500000.safetensors
phase quadrotor3d_slow 15000000
# the second faithful variant: the network of the original's trained checkpoint (docs/quirks.md, Q3)
phase quadrotor3d_slow_relu 15000000
phase office_slow 2000000 $out/quadrotor3d_slow/checkpoint.safetensors
phase office_fast 4000000 $out/office_slow/checkpoint.safetensors
phase quadrotor3d_fast 10000000 $out/quadrotor3d_slow/checkpoint.safetensors
