#!/bin/bash
# One side-by-side sitting (issues 39, 37): lafm vs PyTorch 2.15 at 2 threads, 3 rounds each, on this host's
# kernels and again with AVX2 forced on both sides; lafm's inference with RTC; onnxruntime vs lafm paper inference;
# bench gemm. Pause other jobs first. bench/sitting.sh OUT ONNX_EXPORT_DIR (a paper export: `lafm export onnx`)
set -u
cd "$(dirname "$0")/.."
out=${1:?OUT}
onnx=${2:?ONNX_EXPORT_DIR}
mkdir -p $out
lafm=$PWD/target/release/lafm
grep -m1 "model name" /proc/cpuinfo > $out/cpu.txt; grep -m1 flags /proc/cpuinfo | tr ' ' '\n' | grep -E "avx512|avx2|fma" | tr '\n' ' ' >> $out/cpu.txt
for isa in auto avx2; do
  if [ $isa = avx2 ]; then export LAFM_ISA=avx2 ATEN_CPU_CAPABILITY=avx2 DNNL_MAX_CPU_ISA=AVX2; else unset LAFM_ISA ATEN_CPU_CAPABILITY DNNL_MAX_CPU_ISA; fi
  bash bench/run.sh --lafm $lafm --what train --preset tiny --threads 2 --rounds 3 > $out/$isa-train-tiny.txt 2>&1
  bash bench/run.sh --lafm $lafm --what train --preset paper --batch-size 16 --threads 2 --rounds 3 > $out/$isa-train-paper.txt 2>&1
  bash bench/run.sh --lafm $lafm --what infer --preset paper --threads 2 --rounds 3 > $out/$isa-infer-paper.txt 2>&1
  bash bench/run.sh --lafm $lafm --what infer --preset tiny --threads 2 --rounds 3 > $out/$isa-infer-tiny.txt 2>&1
done
unset LAFM_ISA ATEN_CPU_CAPABILITY DNNL_MAX_CPU_ISA
for r in 1 2 3; do
  RAYON_NUM_THREADS=2 $lafm bench infer --preset paper --iterations 10 --rtc 2>/dev/null | tail -2 >> $out/lafm-infer-paper.txt
  RAYON_NUM_THREADS=2 $lafm bench infer --preset tiny --iterations 20 --rtc 2>/dev/null | tail -2 >> $out/lafm-infer-tiny-rtc.txt
  $PWD/.venv-sim/bin/python tools/onnx/run_policy.py $onnx --bench 10 --threads 2 >> $out/onnx-infer-paper.txt 2>&1
done
RAYON_NUM_THREADS=2 $lafm bench gemm --preset paper --batch-size 1 --iterations 10 > $out/gemm-paper-b1.txt 2>&1
RAYON_NUM_THREADS=2 $lafm bench gemm --preset paper --batch-size 16 --iterations 5 > $out/gemm-paper-b16.txt 2>&1
echo done > $out/DONE
