#!/usr/bin/env bash
# Builds `lafm` with `--features cuda,nccl` on a machine without CUDA or a GPU (SPEC §6): toolkit from
# PyPI (setup.sh), kernels compiled for sm_90 (H100), libcuda linked against a stand-in.
# Leaves the stripped binary and an xz copy to carry (a GPU machine takes 64 MiB) in
# target/cuda-dist/ and prints their sizes. Target dir: $LAFM_CUDA_TARGET (default target/cuda).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
root=$("$here/setup.sh")
export CUDA_ROOT=$root CUDA_PATH=$root CUDA_TOOLKIT_ROOT_DIR=$root
export PATH=$root/bin:$PATH
export LIBRARY_PATH=$root/lib${LIBRARY_PATH:+:$LIBRARY_PATH}
export LD_LIBRARY_PATH=$root/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}
export CUDA_COMPUTE_CAP=${CUDA_COMPUTE_CAP:-90}
export CARGO_TARGET_DIR=${LAFM_CUDA_TARGET:-$repo/target/cuda}
cd "$repo"
# nccl: data-parallel training across GPUs (issue 38); its library comes with PyTorch on the GPU machine.
cargo build --release --locked -p lafm --bin lafm --features cuda,nccl >&2
dist=$repo/target/cuda-dist
mkdir -p "$dist"
strip -o "$dist/lafm" "$CARGO_TARGET_DIR/release/lafm"
xz -T0 -6 -f -k "$dist/lafm"
ls -l "$dist/lafm" "$dist/lafm.xz" >&2
echo "$dist/lafm"
