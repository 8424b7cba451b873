#!/usr/bin/env bash
# Makes .venv-act for act_reference.py: LeRobot 0.4.4 on the torch 2.15 venv of setup.sh (or of
# LAFM_TORCH_VENV, e.g. a shared one), whose site-packages follow this venv's on sys.path.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
venv=${LAFM_ACT_VENV:-$here/../../.venv-act}
base=${LAFM_TORCH_VENV:-$("$here/setup.sh")}
site=$("$base/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
own=$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
echo "$site" > "$own/zz-torch-venv.pth"
"$venv/bin/pip" install -q --no-deps -r "$here/requirements-act.txt"
"$venv/bin/python" -c 'import lerobot, torch; from lerobot.policies.act.modeling_act import ACTPolicy; print("lerobot", lerobot.__version__, "torch", torch.__version__)'
echo "$venv"
