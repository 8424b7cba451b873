#!/usr/bin/env bash
# The openpi client venv tests/serve.rs drives `lafm serve` with, onnxruntime for tests/onnx.rs and
# matplotlib for the results pages' tests (.venv-sim, gitignored); idempotent; prints its python.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
venv=$root/.venv-sim
if ! "$venv/bin/python" -c 'import openpi_client.websocket_client_policy, msgpack, numpy, onnxruntime, onnx, tokenizers, pyarrow, av, matplotlib' 2>/dev/null; then
  [ -x "$venv/bin/python" ] || python3 -m venv "$venv" >&2
  "$venv/bin/pip" install -q -r "$root/sim/requirements-client.txt" -r "$root/tools/onnx/requirements.txt" \
    -r "$root/sim/requirements-report.txt" >&2
fi
echo "$venv/bin/python"
