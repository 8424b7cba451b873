#!/usr/bin/env bash
# Installs the CUDA 13.0 build toolkit from PyPI into a venv (default ~/.cache/lafm/cuda) and prints
# the environment `tools/cuda/build.sh` needs. Idempotent. Dev-time only, not CI.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
venv=${LAFM_CUDA_VENV:-$HOME/.cache/lafm/cuda}
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
stamp="$venv/.installed-$(sha256sum "$here/requirements.txt" | cut -c1-16)"
if [ ! -e "$stamp" ]; then
    "$venv/bin/pip" install -q --no-cache-dir -r "$here/requirements.txt"
    touch "$stamp"
fi
root=$("$venv/bin/python" -c 'import nvidia, os; print(os.path.join(nvidia.__path__[0], "cu13"))')
[ -x "$root/bin/nvcc" ] || { echo "setup.sh: no nvcc under $root/bin" >&2; exit 1; }
# Unversioned names for the linker (the wheels ship only libfoo.so.13).
for lib in "$root"/lib/lib*.so.*; do
    base=${lib%%.so.*}.so
    [ -e "$base" ] || ln -s "$(basename "$lib")" "$base"
done
# NCCL (its own wheel, nvidia/nccl/): header and library where the CUDA build looks.
nccl=$("$venv/bin/python" -c 'import nvidia, os; print(os.path.join(nvidia.__path__[0], "nccl"))')
if [ -d "$nccl/lib" ]; then
    for f in "$nccl"/include/nccl*.h; do [ -e "$root/include/$(basename "$f")" ] || ln -s "$f" "$root/include/"; done
    [ -e "$root/lib/libnccl.so" ] || ln -s "$(ls "$nccl"/lib/libnccl.so.* | head -n 1)" "$root/lib/libnccl.so"
fi
# libcuda.so comes with the driver, which this machine lacks: link against a stand-in with the
# driver's soname that defines every driver API name of cuda.h (the real driver loads at run time).
if [ ! -e "$root/lib/libcuda.so" ]; then
    src=$(mktemp --suffix=.c)
    grep -o '\bcu[A-Z][A-Za-z0-9_]*' "$root/include/cuda.h" | sort -u | sed 's/.*/void &(void) {}/' > "$src"
    cc -shared -fPIC -Wl,-soname,libcuda.so.1 -o "$root/lib/libcuda.so" "$src"
    rm -f "$src"
fi
echo "$root"
