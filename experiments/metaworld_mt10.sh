#!/usr/bin/env bash
# MetaWorld MT10 (issue 19): protocol, main table, ablation screen and confirmation as one resumable
# job graph; see experiments/metaworld_run.py. Usage: experiments/metaworld_mt10.sh [--confirm ARM,...] [--smoke]
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x "${LAFM:-target/release/lafm}" ] || cargo build --release
py=$(sim/setup.sh)
python3 experiments/metaworld_run.py mt10 "$@"
out=runs/mt10; for a in "$@"; do [ "$a" = --smoke ] && out=runs/mt10_smoke; done
"$py" experiments/metaworld_report.py collect mt10 "$out"
"$py" experiments/metaworld_report.py render "$out/metaworld_mt10.json" $([ "$out" = runs/mt10 ] && echo --results docs/results)
