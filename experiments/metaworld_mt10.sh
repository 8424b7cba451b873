#!/usr/bin/env bash
# LAFM vs FM vs FM+LAC on MetaWorld MT10 (issue 7): scripted-expert demos -> LAM -> labelled dataset
# -> three policies with identical architecture, steps and seeds -> rollouts through `lafm serve`
# -> docs/results/metaworld_mt10.md (+ raw JSON). Every stage resumes: rerun the same command.
# The defaults are the configuration of docs/results/metaworld_mt10.md (about 1.2 h on 2 cores).
#
# Usage: experiments/metaworld_mt10.sh [OUT]            (default runs/metaworld_mt10)
# Knobs (env): DEMOS=20 demos per task, SIZE=32 image side, CAMERA=corner2, LAM_STEPS=3000,
#   LAM_SECONDS=0.25 (LAM frame-pair gap; the paper's 1 s spans a whole expert episode here),
#   STEPS=3000 policy steps, SEEDS="0 1 2", METHODS="lafm fm fm_lac", EPISODES=50 eval episodes
#   per task, EXECUTE (actions executed per chunk; default the whole chunk), MAX_STEPS=200 (episode
#   step cap; MetaWorld's own is 500), ABLATION_STEPS="1 2 5 10",
#   RESULTS=docs/results (where the table goes; empty: only OUT).
set -euo pipefail
out=${1:-runs/metaworld_mt10}
demos=${DEMOS:-20} size=${SIZE:-32} camera=${CAMERA:-corner2} lam_steps=${LAM_STEPS:-3000}
steps=${STEPS:-3000} seeds=${SEEDS:-0 1 2} methods=${METHODS:-lafm fm fm_lac} episodes=${EPISODES:-50}
ablation=${ABLATION_STEPS:-1 2 5 10} results=${RESULTS-docs/results} lam_seconds=${LAM_SECONDS:-0.25}
max_steps=${MAX_STEPS:-200}
lafm=${LAFM:-target/release/lafm}
key=observation.images.$camera
[ -x "$lafm" ] || cargo build --release
py=$(sim/setup.sh)
bin=$(dirname "$py")
mkdir -p "$out"
[ -e "$out/started" ] || date +%s > "$out/started"  # wall-clock counts from the first stage, across resumes
t_start=$(cat "$out/started")
stamp() { echo "[$(date +%H:%M:%S)] $*" >&2; }
two_at_a_time() { # label function item...: runs `function item` for the items, two side by side
  local label=$1 fn=$2 i p; shift 2
  local items=("$@")
  for ((i = 0; i < ${#items[@]}; i += 2)); do
    stamp "$label ${items[i]}${items[i+1]:+ and ${items[i+1]}}"
    local pids=()
    $fn ${items[i]} & pids+=($!)
    if [ -n "${items[i+1]:-}" ]; then $fn ${items[i+1]} & pids+=($!); fi
    for p in "${pids[@]}"; do wait "$p" || { echo "$label failed: see $out/*.log" >&2; exit 1; }; done
  done
}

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
    --set "pairs.seconds=$lam_seconds" --steps "$lam_steps" --out "$out/lam" --quiet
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
two_at_a_time training train "${jobs[@]}"

# 5. Rollouts through the server, two at a time; 6. denoising-steps ablation (seed 0, LAFM and FM).
evaluate() { # run denoising_steps seed [result suffix]
  local result=$out/$1${4:-}.eval.json
  [ -e "$result" ] && return
  local port=$((8100 + RANDOM % 800))
  "$lafm" serve --checkpoint "$out/$1" --port "$port" --steps "$2" --quiet &
  local pid=$!
  for _ in $(seq 100); do curl -sf "http://127.0.0.1:$port/healthz" >/dev/null && break; sleep 0.2; done
  MUJOCO_GL=egl "$bin/metaworld" eval --server "ws://127.0.0.1:$port" --tasks mt10 --episodes "$episodes" \
    --seed "$3" --size "$size" ${EXECUTE:+--execute "$EXECUTE"} --max-steps "$max_steps" --out "$result.partial" | tail -n 1
  kill "$pid"; wait "$pid" 2>/dev/null || true
  mv "$result.partial" "$result"
}
first=${seeds%% *}
evals=()
for seed in $seeds; do for m in $methods; do evals+=("${m}_s$seed 10 $seed"); done; done
for m in lafm fm; do for k in $ablation; do
  [ "$k" = 10 ] || evals+=("${m}_s$first $k $first .steps$k")
done; done
two_at_a_time "evaluating (run, denoising steps, seed; $episodes episodes per task)" evaluate "${evals[@]}"
for m in lafm fm; do  # 10 steps is the main evaluation
  [ -e "$out/${m}_s$first.eval.json" ] && cp -n "$out/${m}_s$first.eval.json" "$out/${m}_s$first.steps10.eval.json"
done
for seed in $seeds; do for m in $methods; do
  [ -e "$out/${m}_s$seed.offline.json" ] || "$lafm" eval-offline --checkpoint "$out/${m}_s$seed" --json > "$out/${m}_s$seed.offline.json"
  [ "$m" != lafm ] || [ -e "$out/${m}_s$seed.priors/priors.json" ] || \
    "$lafm" analyze priors --checkpoint "$out/${m}_s$seed" --out "$out/${m}_s$seed.priors" >/dev/null
done; done

"$py" experiments/metaworld_mt10_report.py "$out" --methods $methods --seeds $seeds --ablation $ablation \
  --seconds $(( $(date +%s) - t_start )) ${results:+--results "$results"} --command \
  "DEMOS=$demos SIZE=$size CAMERA=$camera LAM_STEPS=$lam_steps LAM_SECONDS=$lam_seconds STEPS=$steps SEEDS=\"$seeds\" EPISODES=$episodes${EXECUTE:+ EXECUTE=$EXECUTE} MAX_STEPS=$max_steps experiments/metaworld_mt10.sh $out"
