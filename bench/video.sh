#!/usr/bin/env bash
# Built-in video decoders against the ffmpeg feature's, side by side, the binaries interleaved for
# ROUNDS rounds: `lafm bench video` on every mp4 of each dataset (frames/s of the decoder alone) and
# `lafm bench data` on the dataset (loader samples/s: decode + resize + chunking), each against
# ffmpeg's (`--decoder ffmpeg` of the first binary), and the tiny preset's training samples/s
# (`lafm bench train --preset tiny`, the rate the loader must outrun). Prints medians and ratios.
# The binaries are built beforehand (they differ in cargo features / build env):
#   cargo build --release && cp target/release/lafm /tmp/lafm-default
#   cargo build --release --features ffmpeg && cp target/release/lafm /tmp/lafm-ffmpeg
#   bench/video.sh /tmp/lafm-ffmpeg /tmp/lafm-default [OTHER...] -- DATASET...
# Datasets: tools/datasets/make_bench_dataset.py OUT --size 128 --episodes 10 --frames 100 --codec av1|h264
set -euo pipefail
rounds=${ROUNDS:-5}
bins=()
while [ "$1" != -- ]; do bins+=("$1"); shift; done
shift
ffmpeg_bin=${bins[0]}
declare -A runs
field() { grep -o "\"$1\": *[0-9.]*" | grep -o '[0-9.]*$' | xargs printf '%.0f'; }
for _ in $(seq "$rounds"); do
    runs[train]+=" $("${bins[1]:-$ffmpeg_bin}" bench train --preset tiny --json | field samples_per_s)"
    for ds in "$@"; do
        files=$(find "$ds/videos" -name '*.mp4' | sort)
        for b in "${bins[@]}"; do
            # shellcheck disable=SC2086
            out=$("$b" bench video $files --iterations 3)
            mean() { grep -o "$1 [0-9]* frames/s" <<<"$out" | awk '{s += $2; n++} END {printf "%.0f", s / n}'; }
            runs["$ds|$(basename "$b") built-in"]+=" $(mean built-in)"
            runs["$ds|$(basename "$b") built-in data"]+=" $("$b" bench data "$ds" --json | field samples_per_s)"
            if [ "$b" = "$ffmpeg_bin" ]; then
                runs["$ds|ffmpeg"]+=" $(mean ffmpeg)"
                runs["$ds|ffmpeg data"]+=" $("$b" bench data "$ds" --decoder ffmpeg --json | field samples_per_s)"
            fi
        done
    done
done
median() { tr ' ' '\n' <<<"$1" | grep . | sort -n | awk '{v[NR] = $1} END {print v[int((NR + 1) / 2)]}'; }
ratio() { awk -v a="$1" -v b="$2" 'BEGIN {printf "%.2f", a / b}'; }
train=$(median "${runs[train]}")
echo "tiny training: $train samples/s (median of $rounds rounds)"
for ds in "$@"; do
    ff=$(median "${runs["$ds|ffmpeg"]}")
    ffd=$(median "${runs["$ds|ffmpeg data"]}")
    echo "$ds: ffmpeg $ff frames/s, bench data $ffd samples/s (medians of $rounds rounds)"
    for b in "${bins[@]}"; do
        m=$(median "${runs["$ds|$(basename "$b") built-in"]}")
        d=$(median "${runs["$ds|$(basename "$b") built-in data"]}")
        echo "  $(basename "$b") built-in: $m frames/s, $(ratio "$m" "$ff")x ffmpeg; bench data $d samples/s," \
            "$(ratio "$d" "$ffd")x ffmpeg, $(ratio "$d" "$train")x tiny training"
    done
done
