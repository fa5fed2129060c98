#!/usr/bin/env bash
# Renderer frame time for 1,000,000 blocks (and the 10,000 / 100,000 rows) on a real GPU.
# Usage: scripts/gpu-bench.sh [BLOCKS]   (default 1000000). Needs a Vulkan or GL driver for the
# GPU; prints the adapter first, so a run that fell back to lavapipe (llvmpipe) shows it.
# Results go to stdout and to target/gpu-bench-<date>.txt; copy them into docs/performance.md.
set -euo pipefail
cd "$(dirname "$0")/.."
BLOCKS="${1:-1000000}"
# A real GPU, not lavapipe: don't pin the ICD to Mesa's CPU driver.
unset VK_ICD_FILENAMES
unset WGPU_BACKEND
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/dentlab-target}"
mkdir -p target
out="target/gpu-bench-$(date -u +%Y%m%dT%H%M%SZ).txt"
{
  echo "# dentlab gpu-bench, $(date -u), blocks=$BLOCKS"
  command -v nvidia-smi >/dev/null 2>&1 && nvidia-smi --query-gpu=name,driver_version --format=csv,noheader || true
  cargo bench --bench render -- --blocks "$BLOCKS"
} 2>&1 | tee "$out"
if grep -q llvmpipe "$out"; then
  echo "warning: the benchmark ran on llvmpipe (lavapipe), not a GPU" >&2
fi
echo "written to $out"
