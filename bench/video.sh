#!/usr/bin/env bash
# Built-in video decoders against the ffmpeg feature's, side by side: `lafm bench video` on every mp4
# of each dataset, the binaries interleaved for ROUNDS rounds; prints the median frames/s of each and
# its ratio to ffmpeg's. The binaries are built beforehand (they differ in cargo features / build env):
#   cargo build --release && cp target/release/lafm /tmp/lafm-default            # (no nasm on PATH: the bare build)
#   cargo build --release --features av1-asm && cp target/release/lafm /tmp/lafm-asm
#   cargo build --release --features ffmpeg && cp target/release/lafm /tmp/lafm-ffmpeg
#   bench/video.sh /tmp/lafm-ffmpeg /tmp/lafm-default /tmp/lafm-asm -- DATASET...
# Datasets: tools/datasets/make_bench_dataset.py OUT --size 128 --episodes 10 --frames 100 --codec av1|h264
set -euo pipefail
rounds=${ROUNDS:-5}
bins=()
while [ "$1" != -- ]; do bins+=("$1"); shift; done
shift
ffmpeg_bin=${bins[0]}
declare -A runs
for _ in $(seq "$rounds"); do
    for ds in "$@"; do
        files=$(find "$ds/videos" -name '*.mp4' | sort)
        for b in "${bins[@]}"; do
            # shellcheck disable=SC2086
            out=$("$b" bench video $files --iterations 3)
            mean() { grep -o "$1 [0-9]* frames/s" <<<"$out" | awk '{s += $2; n++} END {printf "%.0f", s / n}'; }
            runs["$ds|$(basename "$b") built-in"]+=" $(mean built-in)"
            [ "$b" = "$ffmpeg_bin" ] && runs["$ds|ffmpeg"]+=" $(mean ffmpeg)"
        done
    done
done
median() { tr ' ' '\n' <<<"$1" | grep . | sort -n | awk '{v[NR] = $1} END {print v[int((NR + 1) / 2)]}'; }
for ds in "$@"; do
    ff=$(median "${runs["$ds|ffmpeg"]}")
    echo "$ds: ffmpeg $ff frames/s (median of $rounds rounds)"
    for b in "${bins[@]}"; do
        m=$(median "${runs["$ds|$(basename "$b") built-in"]}")
        echo "  $(basename "$b") built-in: $m frames/s, $(awk -v a="$m" -v b="$ff" 'BEGIN {printf "%.2f", a / b}')x ffmpeg"
    done
done
