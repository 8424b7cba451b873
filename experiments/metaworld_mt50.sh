#!/usr/bin/env bash
# MetaWorld MT50 (issue 20), the LIBERO-90 analog: FM and LAFM in the configuration chosen on MT10
# (5 seeds each), LAFM paper-faithful and FM+LAC (3 seeds), trained for as many passes over the
# demos as the MT10 runs, evaluated under the MT10 protocol; see experiments/metaworld_run.py.
# Usage: experiments/metaworld_mt50.sh [--chosen ARM] (resumable: rerun after an interruption)
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x "${LAFM:-target/release/lafm}" ] || cargo build --release
py=$(sim/setup.sh)
python3 experiments/metaworld_run.py mt50 "$@"
"$py" experiments/metaworld_report.py collect mt50 runs/mt50
"$py" experiments/metaworld_report.py render runs/mt50/metaworld_mt50.json --results docs/results
