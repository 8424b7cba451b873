#!/usr/bin/env bash
# Makes the dev-time PyTorch venv (CPU use; the PyPI wheel is a CUDA build, ~2.7 GB download).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
venv=${LAFM_REF_VENV:-$here/../../.venv-ref}
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install -q -r "$here/requirements.txt"
echo "$venv"
