"""The --set arguments that make an older cqlarm binary train with a newer one's parameters.

Runs a one-trial sweep with each binary, flattens the `experiment` of each run's manifest.json
into `--set` paths (learner.gating_rate, schedule.arms, ...) and prints, one argument a line,
`--set` and `PATH=VALUE` for every path whose value differs. Paths that only one binary has are
named on stderr: the old binary cannot be given them, and the comparison holds only if the new
one's value there is the behaviour the old one had (e.g. learner.selection = "step").

    python3 experiments/speed/pin.py <old cqlarm> <new cqlarm> [scratch dir]

regress.sh and identical.sh use it so that the two binaries they compare train the same learners.
"""

import glob
import json
import shutil
import subprocess
import sys
import tempfile


def flat(value, prefix=""):
    if isinstance(value, dict):
        for key, v in value.items():
            yield from flat(v, f"{prefix}{key}.")
    else:
        yield prefix[:-1], value


def experiment(binary, out):
    shutil.rmtree(out, ignore_errors=True)
    subprocess.run(
        [binary, "sweep", "--seeds", "1", "--scale", "paper", "--trials-per-cycle", "1", "--cycles-elemental", "1",
         "--cycles-composite", "0", "--quiet", "--out", out],
        check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    (manifest,) = glob.glob(f"{out}/*/seed-*/manifest.json")
    with open(manifest) as f:
        return dict(flat(json.load(f)["experiment"]))


def main():
    old_bin, new_bin = sys.argv[1], sys.argv[2]
    scratch = sys.argv[3] if len(sys.argv) > 3 else tempfile.mkdtemp()
    old, new = experiment(old_bin, f"{scratch}/pin-old"), experiment(new_bin, f"{scratch}/pin-new")
    for key in sorted(new):
        if key not in old:
            print(f"pin.py: the old binary has no {key} (the new one's: {json.dumps(new[key])})", file=sys.stderr)
        elif old[key] != new[key]:
            print("--set")
            print(f"{key}={json.dumps(new[key])}")
    for key in sorted(set(old) - set(new)):
        print(f"pin.py: the new binary has no {key} (the old one's: {json.dumps(old[key])})", file=sys.stderr)


if __name__ == "__main__":
    main()
