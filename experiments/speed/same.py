"""Whether two run directories' learners are the same, bit for bit, where a newer binary
writes more than an older one: every metrics.csv column and every checkpoint header field of
the OLD directory must be in NEW with the same text, and the checkpoints' weights must be
byte-identical. Columns or fields that only NEW has (a new measure) are listed, not compared.

    python3 experiments/speed/same.py OLD_DIR NEW_DIR     # exit 1 on any difference
"""
import csv
import json
import pathlib
import sys


def header_and_weights(path):
    b = path.read_bytes()
    start = b.index(b"{")
    end = b.index(b"\n", start)
    return json.loads(b[start:end]), b[end + 1 : -4]


def subset(old, new, where, extra):
    """Every key of old in new with an equal value (recursively); new's other keys noted."""
    if isinstance(old, dict):
        if not isinstance(new, dict):
            return [f"{where}: not an object"]
        diffs = []
        for k, v in old.items():
            if k not in new:
                diffs.append(f"{where}.{k}: missing")
            else:
                diffs += subset(v, new[k], f"{where}.{k}", extra)
        extra.update(f"{where.split('[')[0]}.{k}" for k in new if k not in old)
        return diffs
    if isinstance(old, list):
        if not isinstance(new, list) or len(old) != len(new):
            return [f"{where}: lengths differ"]
        return [d for i, (a, b) in enumerate(zip(old, new)) for d in subset(a, b, f"{where}[{i}]", extra)]
    return [] if old == new else [f"{where}: {old!r} != {new!r}"]


def main(old_dir, new_dir):
    old_dir, new_dir = pathlib.Path(old_dir), pathlib.Path(new_dir)
    diffs, extra, files = [], set(), 0
    for m in sorted(old_dir.rglob("metrics.csv")):
        rel = m.relative_to(old_dir)
        files += 1
        old = list(csv.DictReader(m.open()))
        new = list(csv.DictReader((new_dir / rel).open()))
        if len(old) != len(new):
            diffs.append(f"{rel}: {len(old)} rows against {len(new)}")
            continue
        for i, (a, b) in enumerate(zip(old, new)):
            diffs += [f"{rel} row {i + 1} {k}: {v} != {b.get(k)}" for k, v in a.items() if b.get(k) != v]
        extra.update(k for k in new[0] if k not in old[0]) if new else None
    for c in sorted(old_dir.rglob("checkpoint.bin")):
        rel = c.relative_to(old_dir)
        files += 1
        (ho, wo), (hn, wn) = header_and_weights(c), header_and_weights(new_dir / rel)
        diffs += subset(ho, hn, f"{rel}", extra)
        if wo != wn:
            diffs.append(f"{rel}: the weights differ")
    for d in diffs[:20]:
        print("differs:", d)
    kinds = sorted({e.split("_")[0] + "_…" if e.startswith(("a_", "s_", "b_")) else e.split(".")[-1] for e in extra})
    print(f"{files} files compared, {len(diffs)} differences; only in the new: {', '.join(kinds) or 'nothing'}")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:3]))
