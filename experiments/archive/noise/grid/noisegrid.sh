#!/bin/bash
# Run before the noise ablation got its own σ and α_g: its base then was σ = 0.2, α_g = 0.002,
# so to repeat a row now add --set learner.sigma=0.2 --set learner.gating_rate=0.002 first.
# ABL=baseline runs the baseline instead of the noise ablation.
# usage: noisegrid.sh NAME SET...
name=$1; shift
sets=()
for kv in "$@"; do sets+=(--set "$kv"); done
rm -rf /tmp/ng-$name
cargo run --release --quiet -- sweep --seeds 8 --first-seed 100 --ablation ${ABL:-noise} --out /tmp/ng-$name --quiet "${sets[@]}" > /dev/null 2>/tmp/ng-$name.err
python3 - "$name" <<'PY'
import csv, sys
n=sys.argv[1]
rows=list(csv.DictReader(open(f'/tmp/ng-{n}/summary.csv')))
el=[float(r['greedy_'+t]) for r in rows for t in ('T1','T2','T3')]
dist=sum(len({r['module_of_T1'],r['module_of_T2'],r['module_of_T3']})==3 for r in rows)
dec=sum(r['all_decomposed']=='true' for r in rows)
print(f"{n}: elemental mean {sum(el)/len(el):.3f}, distinct modules {dist}/8, decomposed {dec}/8, diverged {sum(r['diverged']=='true' for r in rows)}")
PY
