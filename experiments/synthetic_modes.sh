#!/usr/bin/env bash
# LAFM vs FM (and FM+LAC) on synthetic:modes, tiny preset, same steps and seeds; prints a table.
# Usage: [METHODS="lafm fm"] [SET="key=value ..."] experiments/synthetic_modes.sh [OUT] [STEPS] [SEEDS]
# (defaults: runs/synthetic_modes, 1500, "0 1 2"; SET holds --set overrides applied to every method)
set -euo pipefail
out=${1:-runs/synthetic_modes}; steps=${2:-1500}; seeds=${3:-0 1 2}; methods=${METHODS:-lafm fm}
lafm=${LAFM:-target/release/lafm}
sets=(); for kv in ${SET:-}; do sets+=(--set "$kv"); done
[ -x "$lafm" ] || cargo build --release
mkdir -p "$out"
for seed in $seeds; do
  # One process per method, one thread each, side by side (2 cores).
  for m in $methods; do
    run="$out/${m}_s$seed"
    if [ -e "$run/checkpoint" ]; then resume=(--resume "$run"); else resume=(--method "$m" --dataset synthetic:modes --steps "$steps" --seed "$seed" --out "$run" "${sets[@]}"); fi
    RAYON_NUM_THREADS=1 "$lafm" train --preset tiny "${resume[@]}" --quiet 2> "$run.log" &
  done
  wait
  for m in $methods; do
    "$lafm" eval-offline --checkpoint "$out/${m}_s$seed" --dataset synthetic:modes --steps 10 --json > "$out/${m}_s$seed.json"
  done
done
python3 - "$out" $methods <<'PY'
import json, statistics, sys, glob, os
out, methods = sys.argv[1], sys.argv[2:]
print(f"| method | seed | action_l1 | transport_cost | transport_cost N(0,I) | ce_accuracy |\n|---|---|---|---|---|---|")
agg = {}
for m in methods:
    for f in sorted(glob.glob(f"{out}/{m}_s*.json")):
        r = json.load(open(f)); seed = os.path.basename(f)[len(m) + 2:-5]
        agg.setdefault(m, []).append(r)
        acc = "-" if r["ce_accuracy"] is None else f'{r["ce_accuracy"]:.3f}'
        print(f'| {m} | {seed} | {r["action_l1"]:.4f} | {r["transport_cost"]:.3f} | {r["transport_cost_gaussian"]:.3f} | {acc} |')
for m, rs in agg.items():
    for k in ("action_l1", "transport_cost"):
        v = [r[k] for r in rs]
        sd = statistics.stdev(v) if len(v) > 1 else 0.0
        print(f"{m} {k}: mean {statistics.mean(v):.4f} std {sd:.4f} (n={len(v)})")
if "lafm" in agg and "fm" in agg:
    for k in ("transport_cost", "action_l1"):
        ratios = [a[k] / b[k] for a, b in zip(agg["lafm"], agg["fm"])]
        print(f"lafm/fm {k} per seed: " + ", ".join(f"{x:.3f}" for x in ratios))
PY
