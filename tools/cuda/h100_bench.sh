#!/usr/bin/env bash
# On a GPU machine (H100; PyTorch with its CUDA 13 libraries installed, no network): runs
# `lafm bench train|infer --device cuda` side by side with the same network in that machine's
# PyTorch (bench/side_by_side.py) and prints the speed ratios. Needs only the repository's
# bench/ + tools/ and the binary from tools/cuda/build.sh (~60 MiB together); about 7 minutes.
# Then a short `lafm train --device cuda` run, resumed once, and its offline evaluation; then a
# world-size-1 NCCL training run (the --features nccl path of data-parallel training).
#   tools/cuda/h100_bench.sh [LAFM_BINARY]      (default target/cuda-dist/lafm, else its .xz copy)
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
lafm=${1:-$repo/target/cuda-dist/lafm}
python=${LAFM_BENCH_PYTHON:-python3}
tmp=$(mktemp -d)
[ -e "$lafm" ] || [ ! -e "$lafm.xz" ] || lafm=$lafm.xz
if [ "${lafm%.xz}" != "$lafm" ]; then  # the carried copy is compressed (64 MiB limit)
  "$python" -c 'import lzma, shutil, sys; shutil.copyfileobj(lzma.open(sys.argv[1]), open(sys.argv[2], "wb"))' "$lafm" "$tmp/lafm"
  chmod +x "$tmp/lafm"
  lafm=$tmp/lafm
fi
lafm=$(realpath "$lafm")
[ -x "$lafm" ] || { echo "h100_bench: no lafm binary at $lafm (build it with tools/cuda/build.sh)" >&2; exit 1; }
# The CUDA libraries lafm links (cublas, curand, nvrtc, cudart 13) come with PyTorch's nvidia wheels.
libs=$("$python" -c 'import os, nvidia; print(":".join(os.path.join(p, d, "lib") for p in nvidia.__path__ for d in ("cu13", "nccl") if os.path.isdir(os.path.join(p, d, "lib"))))')
[ -n "$libs" ] || { echo "h100_bench: no nvidia/cu13/lib next to $python's torch" >&2; exit 1; }
export LD_LIBRARY_PATH=$libs${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader || true
"$python" -c 'import torch; print("torch", torch.__version__, "cuda", torch.version.cuda, torch.cuda.get_device_name(0))'
ldd "$lafm" | grep -E 'cu|nvrtc' || true
run() { timeout "$1" "$python" "$repo/bench/side_by_side.py" --lafm "$lafm" --python "$python" --device cuda --threads 4 "${@:2}"; }
status=0
run 60 --what infer --preset tiny --rounds 3 --iterations 20 || status=1
run 60 --what train --preset tiny --rounds 3 --iterations 20 || status=1
run 90 --what infer --preset paper --rounds 3 --iterations 10 || status=1
run 120 --what train --preset paper --batch-size 64 --rounds 2 --iterations 5 || status=1
run 120 --what train --preset paper --rounds 2 --iterations 3 || status=1
timeout 60 "$lafm" train --device cuda --preset tiny --dataset synthetic:modes --steps 100 --out "$tmp/run" --quiet \
  && timeout 30 "$lafm" train --resume "$tmp/run" --steps 150 --quiet \
  && tail -n 1 "$tmp/run/metrics.jsonl" && timeout 30 "$lafm" eval-offline --checkpoint "$tmp/run" || status=1
# Data-parallel training's NCCL path at world size 1 (issue 38): LAFM_NCCL_ID_FILE turns it on for
# one process; the gradients, SyncBN sums and host values go through NCCL's all-reduce.
LAFM_NCCL_ID_FILE=$tmp/nccl-id timeout 60 "$lafm" train --device cuda --preset tiny --dataset synthetic:modes --steps 20 \
  --set train.checksum_every=10 --out "$tmp/nccl" --quiet && tail -n 1 "$tmp/nccl/metrics.jsonl" || status=1
exit $status
