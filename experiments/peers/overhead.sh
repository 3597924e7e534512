#!/usr/bin/env bash
# The Python face's overhead at one size, interleaved (A B C, R rounds) so that the shared
# machine's drift falls on all three alike: the kernel alone (arm_step, event-free periods),
# the Rust environment (env_step: random actions, autoreset), and ArmVectorEnv.step from
# Python (bench_cqlarm.py in the peers' venv). Prints substeps/s per round and the medians.
#
#   bash experiments/peers/overhead.sh [B=16384] [threads=2] [rounds=5]
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
B="${1:-16384}"; T="${2:-2}"; R="${3:-5}"
PY="${VENV:-/tmp/peers-venv}/bin/python"
cd "$ROOT"
cargo bench --bench arm_step --no-run -q 2>/dev/null; cargo bench --bench env_step --no-run -q 2>/dev/null
rate() { grep -A3 "^$1" | grep thrpt | head -1 | sed -E 's/.*\[[^ ]+ [^ ]+ ([0-9.]+) ([KMG])elem.*/\1 \2/' | awk '{m=($2=="G")?1e9:($2=="M")?1e6:1e3; printf "%.4g", $1*m}'; }
echo "== $(date -u +%FT%TZ) $(lscpu | sed -n 's/^Model name:\s*//p') B=$B threads=$T"
for r in $(seq "$R"); do
  k=$(cargo bench --bench arm_step -- "lanes_f32/threads_$T/$B\$" 2>&1 | rate "lanes_f32/threads_$T/$B")
  e=$(cargo bench --bench env_step -- "env_step/threads_$T/$B\$" 2>&1 | rate "env_step/threads_$T/$B")
  p=$(cd "$HERE" && "$PY" bench_cqlarm.py --num-envs "$B" --num-threads "$T" --seconds 2 | python3 -c 'import json,sys; print(json.loads(sys.stdin.readline())["rk4_steps_per_s"])')
  echo "round $r: kernel $k  env $e  python $p"
done | tee /tmp/overhead.txt
python3 - <<'PY'
import statistics as st
rows = [l.split() for l in open("/tmp/overhead.txt") if l.startswith("round")]
k, e, p = ([float(r[i]) for r in rows] for i in (3, 5, 7))
mk, me, mp = st.median(k), st.median(e), st.median(p)
print(f"medians (substeps/s): kernel {mk:.3g}, env {me:.3g}, python {mp:.3g}")
print(f"python / kernel {mp / mk:.2f}, env / kernel {me / mk:.2f}, python / env {mp / me:.2f}")
print("per round python / kernel: " + ", ".join(f"{b / a:.2f}" for a, b in zip(k, p)))
PY
