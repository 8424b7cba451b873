#!/usr/bin/env bash
# Data-parallel training speed on one machine (issue 38): samples/s of 1 process x 2 threads
# against 2 ranks x 1 thread (mpirun, --features mpi), tiny and paper presets, interleaved.
#   bench/data_parallel.sh [--lafm BIN] [--rounds R]      (BIN: a --features mpi build)
# samples/s: the engine's per-step values (metrics.jsonl, logged every step) over the steps after
# the first two, combined as total samples / total time.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/.." && pwd)
lafm= rounds=2
while [ $# -gt 0 ]; do
    case $1 in
        --lafm) lafm=$2; shift 2 ;;
        --rounds) rounds=$2; shift 2 ;;
        *) echo "unknown argument $1" >&2; exit 2 ;;
    esac
done
if [ -z "$lafm" ]; then
    (cd "$repo" && cargo build --release --locked -p lafm --bin lafm --features mpi >&2)
    lafm=${CARGO_TARGET_DIR:-$repo/target}/release/lafm
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export OMPI_MCA_btl_vader_single_copy_mechanism=none
mpi=(mpirun --allow-run-as-root --oversubscribe --bind-to none -np 2 -x RAYON_NUM_THREADS=1)
tiny=(--preset tiny --dataset synthetic:modes --steps 101 --quiet --set train.log_every=1)
paper=(--preset paper --dataset synthetic:modes --steps 7 --quiet --set train.batch_size=8 --set train.log_every=1)
# samples/s of steps 3..N (after two warm-up steps) from metrics.jsonl's per-step values (their harmonic mean).
rate() { python3 -c 'import json,sys; v=[json.loads(l)["samples_per_s"] for l in open(sys.argv[1])][2:]; print(f"{len(v)/sum(1/x for x in v):.1f}")' "$1/metrics.jsonl"; }
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg) (1/5/15 min), $(nproc) cores"
for r in $(seq "$rounds"); do
    for preset in tiny paper; do
        declare -n args=$preset
        RAYON_NUM_THREADS=2 "$lafm" train "${args[@]}" --out "$tmp/$preset-1x2-$r" 2>/dev/null
        "${mpi[@]}" "$lafm" train "${args[@]}" --out "$tmp/$preset-2x1-$r" 2>/dev/null
        echo "round $r $preset: 1 process x 2 threads $(rate "$tmp/$preset-1x2-$r") samples/s, 2 ranks x 1 thread $(rate "$tmp/$preset-2x1-$r") samples/s"
    done
done
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
