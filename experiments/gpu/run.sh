#!/usr/bin/env bash
# The GPU check of issue 5 as one short prepared script.
#
#   bash experiments/gpu/run.sh build    # here, with cargo: builds the GPU parity tests and the
#                                        # gpu_q bench into experiments/gpu/bin/ (git-ignored)
#   bash experiments/gpu/run.sh run      # on the GPU machine (no Rust there): runs them
#
# With the device tool: after `build`, and once the Vulkan loader debs are in .gl/ (the
# device README's one-time step), call run with carry [".gl", "experiments/gpu/bin"] and
#   bash experiments/gpu/run.sh run
# It unpacks the loader, points Vulkan at the NVIDIA driver, runs the parity tests with
# CQLARM_REQUIRE_GPU=1 (so no adapter is a failure, not a skip), then times gpu_q (GPU
# against one core of the machine's CPU, batches 1e3 … 1e6) and writes everything to $OUT.
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
BIN="$HERE/bin"
OUT="${OUT:-$ROOT/gpu-results}"

case "${1:-run}" in
build)
  cd "$ROOT"
  mkdir -p "$BIN"
  exe() { python3 -c 'import json,sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m.get("executable") and m["target"]["name"] == sys.argv[1]:
        print(m["executable"])' "$1" | tail -1; }
  cp "$(cargo test --release --features gpu --test gpu --no-run --message-format=json 2>/dev/null | exe gpu)" "$BIN/gpu_tests"
  cp "$(cargo bench --features gpu --bench gpu_q --no-run --message-format=json 2>/dev/null | exe gpu_q)" "$BIN/gpu_q"
  strip "$BIN"/*    # the debug info would take the pair past the device tool's 64 MiB
  ls -la "$BIN"
  ;;
run)
  mkdir -p "$OUT"
  cd "$ROOT"
  if [ -d .gl ] && ls .gl/*.deb >/dev/null 2>&1; then
    for f in .gl/*.deb; do dpkg -x "$f" /; done
    ldconfig
  fi
  nvidia_icd=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
  if [ -f "$nvidia_icd" ]; then
    export VK_DRIVER_FILES="$nvidia_icd"
  fi
  export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
  chmod 700 "$XDG_RUNTIME_DIR"
  {
    echo "== $(date -u +%FT%TZ) $(nproc) CPUs: $(sed -n 's/^model name\s*: //p' /proc/cpuinfo | head -1)"
    command -v nvidia-smi >/dev/null && nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader || true
  } | tee "$OUT/machine.txt"
  # The CLI test needs the cqlarm binary at its build path: it runs in CI, not here.
  CQLARM_REQUIRE_GPU=1 "$BIN/gpu_tests" --test-threads 1 --nocapture --skip eval_and_sweep_give_the_same_numbers 2>&1 | tee "$OUT/parity.txt"
  # criterion writes under target/; short measurements keep the call within minutes.
  CRITERION_HOME="$OUT/criterion" "$BIN/gpu_q" --bench --warm-up-time 0.5 --measurement-time 2 2>&1 \
    | grep -E '^(gpu_q|\s+thrpt: +\[[0-9])' | tee "$OUT/gpu_q.txt"
  ;;
*)
  echo "usage: $0 build|run" >&2
  exit 2
  ;;
esac
