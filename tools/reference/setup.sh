#!/usr/bin/env bash
# Makes the dev-time PyTorch venv (CPU use; the PyPI wheel is a CUDA build, ~2.7 GB download).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
venv=${LAFM_REF_VENV:-$here/../../.venv-ref}
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
grep -v '^torchvision' "$here/requirements.txt" > "$venv/requirements-no-tv.txt"
"$venv/bin/pip" install -q -r "$venv/requirements-no-tv.txt"
"$venv/bin/pip" install -q --no-deps "$(grep '^torchvision' "$here/requirements.txt")"
echo "$venv"
