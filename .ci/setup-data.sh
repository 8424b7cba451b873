#!/usr/bin/env bash
# For the optional `ffmpeg` feature only: system ffmpeg libraries (Debian bookworm: ffmpeg 5.1 with dav1d for AV1) for the LeRobot video
# reader (crate ffmpeg-next), plus clang for its bindgen step. Idempotent.
set -euo pipefail
pkgs="libavcodec-dev libavformat-dev libavutil-dev libswscale-dev libavfilter-dev libavdevice-dev pkg-config clang libclang-dev"
if pkg-config --exists libavcodec libavformat libavutil libswscale libavfilter libavdevice 2>/dev/null && command -v clang >/dev/null; then
    exit 0
fi
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
# shellcheck disable=SC2086
$sudo apt-get install -y -qq $pkgs >/dev/null
