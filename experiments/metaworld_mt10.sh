#!/usr/bin/env bash
# LAFM vs FM vs FM+LAC on MetaWorld MT10 (issue 7): scripted-expert demos -> LAM -> labelled dataset
# -> three policies with identical architecture, steps and seeds -> rollouts through `lafm serve`
# -> docs/results/metaworld_mt10.md (+ raw JSON). Every stage resumes: rerun the same command.
#
# Usage: experiments/metaworld_mt10.sh [OUT]            (default runs/metaworld_mt10)
# Knobs (env): DEMOS=20 demos per task, SIZE=64 image side, CAMERA=corner2, LAM_STEPS=3000,
#   STEPS=6000 policy steps, SEEDS="0 1 2", METHODS="lafm fm fm_lac", EPISODES=10 eval episodes
#   per task, EXECUTE (actions executed per chunk; default the whole chunk), MAX_STEPS (episode step
#   cap; default MetaWorld's 500), ABLATION_STEPS="1 2 5 10",
#   RESULTS=docs/results (where the table goes; empty: only OUT).
set -euo pipefail
out=${1:-runs/metaworld_mt10}
demos=${DEMOS:-20} size=${SIZE:-64} camera=${CAMERA:-corner2} lam_steps=${LAM_STEPS:-3000}
steps=${STEPS:-6000} seeds=${SEEDS:-0 1 2} methods=${METHODS:-lafm fm fm_lac} episodes=${EPISODES:-10}
ablation=${ABLATION_STEPS:-1 2 5 10} results=${RESULTS-docs/results}
lafm=${LAFM:-target/release/lafm}
key=observation.images.$camera
[ -x "$lafm" ] || cargo build --release
py=$(sim/setup.sh)
bin=$(dirname "$py")
mkdir -p "$out"
t_start=$(date +%s)
stamp() { echo "[$(date +%H:%M:%S)] $*" >&2; }

# 1. Demos (successful expert episodes only).
if [ ! -e "$out/demos/meta/info.json" ]; then
  stamp "generating $demos demos per MT10 task at ${size}px ($camera)"
  MUJOCO_GL=egl "$bin/metaworld" generate --tasks mt10 --episodes "$demos" --cameras "$camera" \
    --size "$size" --out "$out/demos" | tail -n 3
fi
"$lafm" dataset validate "$out/demos" >/dev/null

# 2. LAM on the demo videos, 3. labels.
if [ ! -e "$out/lam/checkpoint" ]; then
  stamp "training the LAM ($lam_steps steps)"
  "$lafm" lam train --dataset "$out/demos" --camera "$key" --preset tiny --set "model.image_size=$size" \
    --steps "$lam_steps" --out "$out/lam" --quiet
elif ! grep -q "\"step\": $lam_steps" "$out/lam/checkpoint/state.json"; then
  "$lafm" lam train --resume "$out/lam" --quiet
fi
if [ ! -e "$out/labelled/meta/info.json" ]; then
  stamp "labelling"
  "$lafm" lam label --checkpoint "$out/lam" --dataset "$out/demos" --camera "$key" --out "$out/labelled" --quiet
fi
codes=$(python3 -c "import json;print(json.load(open('$out/lam/checkpoint/config.json'))['config']['model']['num_codes'])")

# 4. Policies: two processes side by side, one thread each (2 cores).
train() { # method seed
  local run="$out/$1_s$2"
  if [ -e "$run/checkpoint" ]; then
    RAYON_NUM_THREADS=1 "$lafm" train --resume "$run" --quiet 2>>"$run.log"
  else
    RAYON_NUM_THREADS=1 "$lafm" train --preset tiny --method "${1//_/-}" --dataset "$out/labelled" --steps "$steps" \
      --seed "$2" --out "$run" --set "model.backbone.image_size=$size" --set "model.num_codes=$codes" \
      --set "data.cameras=[\"$key\"]" --quiet 2>>"$run.log"
  fi
}
jobs=()
for seed in $seeds; do for m in $methods; do jobs+=("$m $seed"); done; done
for ((i = 0; i < ${#jobs[@]}; i += 2)); do
  stamp "training ${jobs[i]}${jobs[i+1]:+ and ${jobs[i+1]}}"
  pids=()
  train ${jobs[i]} & pids+=($!)
  if [ -n "${jobs[i+1]:-}" ]; then train ${jobs[i+1]} & pids+=($!); fi
  for p in "${pids[@]}"; do wait "$p" || { echo "training failed: see $out/*.log" >&2; exit 1; }; done
done

# 5. Rollouts through the server; 6. denoising-steps ablation (seed 0, LAFM and FM).
evaluate() { # run denoise_steps seed result
  [ -e "$4" ] && return
  local port=$((8100 + RANDOM % 800))
  "$lafm" serve --checkpoint "$1" --port "$port" --steps "$2" --quiet &
  local pid=$!
  for _ in $(seq 100); do curl -sf "http://127.0.0.1:$port/healthz" >/dev/null && break; sleep 0.2; done
  MUJOCO_GL=egl "$bin/metaworld" eval --server "ws://127.0.0.1:$port" --tasks mt10 --episodes "$episodes" \
    --seed "$3" --size "$size" ${EXECUTE:+--execute "$EXECUTE"} ${MAX_STEPS:+--max-steps "$MAX_STEPS"} --out "$4" | tail -n 1
  kill "$pid"; wait "$pid" 2>/dev/null || true
}
for seed in $seeds; do for m in $methods; do
  stamp "evaluating ${m}_s$seed ($episodes episodes per task)"
  evaluate "$out/${m}_s$seed" 10 "$seed" "$out/${m}_s$seed.eval.json"
done; done
first=${seeds%% *}
for m in lafm fm; do for k in $ablation; do
  stamp "ablation: ${m}_s$first with $k denoising steps"
  evaluate "$out/${m}_s$first" "$k" "$first" "$out/${m}_s$first.steps$k.eval.json"
done; done
for seed in $seeds; do for m in $methods; do
  [ -e "$out/${m}_s$seed.offline.json" ] || "$lafm" eval-offline --checkpoint "$out/${m}_s$seed" --json > "$out/${m}_s$seed.offline.json"
done; done

python3 experiments/metaworld_mt10_report.py "$out" --methods $methods --seeds $seeds --ablation $ablation \
  --seconds $(( $(date +%s) - t_start )) ${results:+--results "$results"}
