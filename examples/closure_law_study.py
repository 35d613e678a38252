"""Closure-law study: a guide-vane closure law of your own beside the paper's case 1.2.

A 100 % load rejection (the breaker opens at t = 0) with a two-stage fast-slow closure law built
in code, run through the three FMUs, compared with the paper's case 1.2 (section 5, parameter set
``fit5``), checked against the load-rejection guarantee of NB/T 10342-2019 and against a plant's
stricter limit, and plotted.

Run it as a script, ``python examples/closure_law_study.py [OUT_DIR]`` (the plot goes to OUT_DIR,
or to a new temporary folder), or cell by cell (``# %%``) in an editor that knows the marker
(VS Code, Spyder, PyCharm, Jupytext). It takes a few seconds; the first run also builds the FMUs
into the per-user cache.
"""

# %% Set-up: where the plot goes, where the paper's scenarios are
import sys
import tempfile
from pathlib import Path

import matplotlib

if "ipykernel" not in sys.modules:  # a script: draw into files only
    matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pandas as pd

import hydrocosim
from hydrocosim import Scenario

args = [a for a in sys.argv[1:] if not a.startswith("-")]
OUT = Path(args[0]) if args else Path(tempfile.mkdtemp(prefix="closure-law-study-"))
HERE = Path(__file__).resolve().parent if "__file__" in globals() else Path.cwd()
SCENARIOS = HERE.parent / "scenarios"

# %% A closure law built in code
# (time [s], opening [pu]) points, linear in between: fast to 0.55 in 4 s, then slowly shut
# at 20 s. The paper's fast-slow laws turn at 0.7, 0.6 and 0.5 (cases 1.1-1.3, Table 2).
my_law = Scenario.closure_law([(0.0, 1.0), (4.0, 0.55), (20.0, 0.0)], case="fast-slow 0.55")
STEP = 0.02  # coupling step [s]; Gauss-Seidel with extrapolation is accurate to ~1e-5 here

# %% Run it, and the paper's case 1.2 from its scenario file
mine = hydrocosim.run(my_law, step=STEP)
paper_case = hydrocosim.run(SCENARIOS / "closure" / "fit5" / "case-1.2.toml", step=STEP)
assert mine.complete and paper_case.complete, (mine.error, paper_case.error)
print(mine.summary["end_reason"] or "ran to the end time")

# %% Compare: maxima (over the whole run; here they lie within [0, T_close]), beside what the
# paper reports for case 1.2
# (speed and head agree with the paper; the rotor amplitude does not: the unit decelerates
# through the lateral critical speed before T_close, see the README, "The paper's cases")
paper = paper_case.scenario.paper
keys = ("speed_max", "speed_max_time", "head_max", "head_max_time", "rotor_x_max_mm")
comparison = pd.DataFrame(
    {
        "my law": [mine.summary[k] for k in keys],
        "case 1.2": [paper_case.summary[k] for k in keys],
        "case 1.2, paper": [
            paper.speed_max,
            paper.speed_max_time,
            paper.head_max,
            paper.head_max_time,
            paper.rotor_x_max_mm,
        ],
    },
    index=list(keys),
)
print(comparison.round(3).to_string())

# %% Guarantee check: speed rise <= 45 %, head rise <= 30 % (NB/T 10342-2019, the default)
for name, out in (("my law", mine), ("case 1.2", paper_case)):
    s = out.summary
    verdict = "pass" if s["guarantee_pass"] else "fail"
    print(f"{name}: speed rise {s['speed_rise']:.1%}, head rise {s['head_rise']:.1%}: {verdict}")

# a plant of its own with a stricter speed-rise limit: any scenario field is an override
strict = hydrocosim.run(my_law, step=STEP, overrides={"guarantee.speed_rise_limit": 0.35})
verdict = "pass" if strict.record["guarantee_pass"] else "fail"
print(f"my law against a 35 % speed-rise limit: {verdict}")

# %% Plot speed, head and opening of both laws
fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 7))
for name, out in (("my law", mine), ("case 1.2", paper_case)):
    f = out.frame
    axes[0].plot(f["time"], f["Shafting.speed"], label=name)
    axes[1].plot(f["time"], f["PenstockTurbine.head"], label=name)
    axes[2].plot(f["time"], f["GovernorServo.opening"], label=name)
for ax, label in zip(axes, ("speed X [pu]", "head H [pu]", "opening Y [pu]"), strict=True):
    ax.set_ylabel(label)
    ax.grid(True, alpha=0.3)
axes[0].axhline(1.45, color="k", lw=0.8, ls="--")
axes[1].axhline(1.30, color="k", lw=0.8, ls="--")
axes[0].legend()
axes[-1].set_xlabel("time [s]")
fig.tight_layout()
OUT.mkdir(parents=True, exist_ok=True)
plot_file = OUT / "closure_law_study.png"
fig.savefig(plot_file, dpi=100)
plt.close(fig)
print(f"plot written to {plot_file}")
