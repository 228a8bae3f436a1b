#!/usr/bin/env bash
# The GPU measurement of issue #21, ready to run on any machine with a wgpu adapter (Mesa's
# lavapipe here; a real card where one is lent): the kernels bench (features + LLNF at
# 1024…65536 points, one tracker update, the lockstep batch of 1, 16 and 256 targets, each
# on the CPU and the GPU) and the many-targets bench at 1280×720 (64 targets: one CPU
# thread, all cores, and the GPU path). Each figure is printed as one line, with the
# adapter's name first; the full criterion output goes to $OUT_DIR (default: a temporary
# folder).
#
# usage: scripts/gpu_bench.sh [--quick]
#   --quick   shorter measurements (criterion's --measurement-time 1, --warm-up-time 0.3)
set -euo pipefail
cd "$(dirname "$0")/.."
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp}"

quick=()
case "${1:-}" in
  --quick) quick=(--measurement-time 1 --warm-up-time 0.3) ;;
  "") ;;
  *) echo "gpu_bench.sh: unknown argument '$1' (usage: scripts/gpu_bench.sh [--quick])" >&2; exit 2 ;;
esac
out="${OUT_DIR:-$(mktemp -d)}"
mkdir -p "$out"

# criterion prints "<name>\n  time: [lo mid hi]" (or "thrpt:" with a throughput); one line
# per bench: name, the middle estimate and its unit
summarise() {
  awk '
    /change:/ { skip = 1; next }
    /^[A-Za-z0-9_]+\/[^ ]+/ { name = $1; skip = 0 }
    skip { next }
    /time:/  { for (i = 1; i <= NF; i++) if ($i ~ /^\[/) { print "  " name ": " $(i+2) " " $(i+3) " per iteration"; break } }
    /thrpt:/ { for (i = 1; i <= NF; i++) if ($i ~ /^\[/) { print "  " name ": " $(i+2) " " $(i+3); break } }
  ' "$1"
}

echo "== kernels (cargo bench --bench kernels): features + LLNF, tracker update, batch of targets"
cargo bench --bench kernels -- --noplot "${quick[@]}" >"$out/kernels.txt" 2>&1 || {
  tail -20 "$out/kernels.txt"; exit 1; }
grep -m1 -E "^(GPU adapter|no GPU)" "$out/kernels.txt" || true
if ! grep -q "/gpu" "$out/kernels.txt"; then
  echo "gpu_bench.sh: no GPU rows in the kernels bench (no wgpu adapter): install Mesa's lavapipe (mesa-vulkan-drivers) or run where a GPU is" >&2
  exit 1
fi
summarise "$out/kernels.txt"

echo "== many targets (cargo bench --bench multi), 1280x720, 64 targets: target updates per second"
cargo bench --bench multi -- --noplot "${quick[@]}" "targets_1280x720/(cpu_1_thread|cpu_all_cores|gpu)/64$" \
  >"$out/multi.txt" 2>&1 || { tail -20 "$out/multi.txt"; exit 1; }
grep -m1 -E "^(GPU adapter|no GPU)" "$out/multi.txt" || true
summarise "$out/multi.txt"
echo "(criterion's full output: $out)"
