#!/usr/bin/env bash
# Side-by-side benchmark: `lafm bench train|infer|gemm` vs the same work in PyTorch eager, interleaved.
#   bench/run.sh [--lafm BIN] [side_by_side.py args: --what train|infer|gemm --preset tiny|paper --threads N ...]
# PyTorch comes from $LAFM_BENCH_PYTHON if set, else a venv at $LAFM_BENCH_VENV
# (default ~/.cache/lafm/venv-bench) that this script creates from bench/requirements.txt (~4 GB).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/.." && pwd)
lafm=
if [ "${1:-}" = --lafm ]; then lafm=$2; shift 2; fi
if [ -z "$lafm" ]; then
    (cd "$repo" && cargo build --release --locked -p lafm --bin lafm >&2)
    lafm=${CARGO_TARGET_DIR:-$repo/target}/release/lafm
fi
python=${LAFM_BENCH_PYTHON:-}
if [ -z "$python" ]; then
    venv=${LAFM_BENCH_VENV:-$HOME/.cache/lafm/venv-bench}
    [ -x "$venv/bin/python" ] || python3 -m venv "$venv"
    stamp="$venv/.installed-$(sha256sum "$here/requirements.txt" | cut -c1-16)"
    if [ ! -e "$stamp" ]; then
        "$venv/bin/pip" install -q -r "$here/requirements.txt"
        touch "$stamp"
    fi
    python=$venv/bin/python
fi
exec "$python" "$here/side_by_side.py" --lafm "$lafm" --python "$python" "$@"
