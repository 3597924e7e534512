#!/usr/bin/env bash
# The Python face's overhead at one size, interleaved (A B C, R rounds) so that the shared
# machine's drift falls on all three alike: the kernel alone (arm_step, event-free periods),
# the Rust environment (env_step: random actions, autoreset), and ArmVectorEnv.step from
# Python (bench_cqlarm.py in the peers' venv) with the persistent buffers (copy=False) and
# with fresh arrays (copy=True, the default). Prints substeps/s per round and the medians.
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
  py() { (cd "$HERE" && "$PY" bench_cqlarm.py --num-envs "$B" --num-threads "$T" --seconds 2 --copy "$1" | python3 -c 'import json,sys; print(json.loads(sys.stdin.readline())["rk4_steps_per_s"])'); }
  p=$(py false); c=$(py true)
  echo "round $r: kernel $k  env $e  python $p  python-copy $c"
done | tee /tmp/overhead.txt
python3 - <<'PY'
import statistics as st
rows = [l.split() for l in open("/tmp/overhead.txt") if l.startswith("round")]
k, e, p, c = ([float(r[i]) for r in rows] for i in (3, 5, 7, 9))
mk, me, mp, mc = st.median(k), st.median(e), st.median(p), st.median(c)
print(f"medians (substeps/s): kernel {mk:.3g}, env {me:.3g}, python copy=False {mp:.3g}, python copy=True (the default) {mc:.3g}")
print(f"copy=False / kernel {mp / mk:.2f}, copy=True / kernel {mc / mk:.2f}, env / kernel {me / mk:.2f}, copy=True / copy=False {mc / mp:.2f}")
print("per round copy=False / kernel: " + ", ".join(f"{b / a:.2f}" for a, b in zip(k, p)))
print("per round copy=True / kernel: " + ", ".join(f"{b / a:.2f}" for a, b in zip(k, c)))
PY
