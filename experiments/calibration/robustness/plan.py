"""Writes grid.toml, the robustness grid around the pre-registered set (issue 46, item 3).

Points: α_g ∈ {0.002, 0.0035, 0.006} × α_b/α_g ∈ {0.2, 0.4, 0.8} × selection ∈ {step, stage};
at each, the presets whose claims move with the rates (baseline: rows 1–3, 3b, 10; six-modules:
row 4; singh-rules: row 8). A variant is named `<preset>_<point>`, the point
`g<α_g>-r<ratio>-<selection>`; `cqlarm report` judges the claims per point. Every other
parameter is the pre-registered set's (`Scale::learner`). Run on calibration seeds 1000–1003:

    python3 experiments/calibration/robustness/plan.py
    cqlarm sweep --plan experiments/calibration/robustness/grid.toml --seeds 4 --first-seed 1000 \
        --out runs/robustness
    cqlarm report runs/robustness --out experiments/calibration/robustness/report

or in two halves (`grid-step.toml`, `grid-stage.toml`), each its own sweep, reported together.
"""

from pathlib import Path

GATING = [0.002, 0.0035, 0.006]
RATIO = [0.2, 0.4, 0.8]
SELECTION = ["step", "stage"]
PRESETS = ["baseline", "six-modules", "singh-rules"]


def point(g: float, r: float, s: str) -> str:
    return f"g{g}-r{r}-{s}"


def plan(name: str, selections: list[str]) -> None:
    lines = [
        "# The robustness grid around the pre-registered set (written by plan.py; do not edit).",
        f"# cqlarm sweep --plan experiments/calibration/robustness/{name} --seeds 4 --first-seed 1000 --out runs/robustness",
        "# Not an ablation: each point sets the gating rate, the bias rate and the switch's reading.",
        "",
    ]
    for g in GATING:
        for r in RATIO:
            for s in selections:
                for preset in PRESETS:
                    bias = round(g * r, 10)
                    lines += [
                        "[[variant]]",
                        f'name = "{preset}_{point(g, r, s)}"',
                        f'preset = "{preset}"',
                        f'set = {{ "learner.gating_rate" = {g}, "learner.bias_rate" = {bias}, "learner.selection" = "{s}" }}',
                        "",
                    ]
    Path(__file__).with_name(name).write_text("\n".join(lines))


def main() -> None:
    # The whole grid, and its two halves by the switch's reading (one sweep each, for a
    # machine that cannot run the whole in one sitting).
    plan("grid.toml", SELECTION)
    for s in SELECTION:
        plan(f"grid-{s}.toml", [s])


if __name__ == "__main__":
    main()
