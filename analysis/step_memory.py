"""What a ramp step's taps remember: the previous Gamma, or the phase of a 2-cycle.

Two facts choose how many of a step's last taps the steps table may average
(analysis.taps_averaged, docs/reproduction.md): whether a tap still carries the previous Gamma
(tap k minus the step's last tap, per branch: on the down branch a tap that remembers the
larger Gamma is looser, on the up branch denser) and how often a deterministic tap holds the
chain in a 2-cycle (the packing alternating tap by tap: a step's taps a, b, a with a != b), which
one kept tap samples at one phase. Packings are told apart by gap code.

Units: phi dimensionless.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from analysis.steps import STEP_KEYS

_STEP = list(STEP_KEYS)
COLUMNS = (*STEP_KEYS, "protocol", "tap", "phi", "gap_code")
"""The taps columns these tables read."""


def _ordered_ramp(taps: pd.DataFrame) -> pd.DataFrame:
    ramp = taps.loc[taps["protocol"] == "ramp"].sort_values([*_STEP, "tap"], kind="stable")
    return ramp.assign(_k=ramp.groupby(_STEP, sort=False, dropna=False).cumcount())


def alternating_share(taps: pd.DataFrame) -> pd.DataFrame:
    """Per scene and branch: the steps of at least three taps, and the share whose last three
    taps are a 2-cycle (first = last != middle gap code) or one packing (all three the same)."""
    ramp = _ordered_ramp(taps)
    rows = []
    for (scene, direction), g in ramp.groupby(["scene", "direction"], sort=True):
        codes = g.groupby(_STEP, sort=False, dropna=False)["gap_code"].agg(list)
        last3 = [c[-3:] for c in codes if len(c) >= 3]
        cycle = [a == c != b for a, b, c in last3]
        same = [a == b == c for a, b, c in last3]
        rows.append(
            {
                "scene": scene,
                "direction": direction,
                "steps": len(last3),
                "two_cycle": float(np.mean(cycle)) if last3 else np.nan,
                "one_packing": float(np.mean(same)) if last3 else np.nan,
            }
        )
    return pd.DataFrame(rows)


def memory_of_previous_gamma(taps: pd.DataFrame) -> pd.DataFrame:
    """Per scene, branch and position k of a tap in its step (0 = the first at the new Gamma,
    the last one left out): the mean of phi_k minus the step's last phi over the steps that
    have both, its standard error and the count."""
    ramp = _ordered_ramp(taps)
    last = ramp.groupby(_STEP, sort=False, dropna=False)["phi"].transform("last")
    size = ramp.groupby(_STEP, sort=False, dropna=False)["phi"].transform("size")
    before = ramp.assign(d=ramp["phi"] - last).loc[ramp["_k"] < size - 1]
    g = before.groupby(["scene", "direction", "_k"], sort=True)["d"]
    out = g.agg(mean="mean", sem="sem", count="size").reset_index()
    return out.rename(columns={"_k": "tap_in_step"})


def memory_markdown(taps: pd.DataFrame) -> str:
    """Both tables as one markdown table, a row per scene and branch (phi differences x 1e3)."""
    share = alternating_share(taps).set_index(["scene", "direction"])
    memory = memory_of_previous_gamma(taps)
    positions = sorted(memory["tap_in_step"].unique())
    head = " | ".join(f"tap {k + 1} − last (×1e3)" for k in positions)
    lines = [
        f"| scene | branch | steps | 2-cycle steps | one-packing steps | {head} |",
        "| --- | --- | --- | --- | --- | " + " | ".join("---" for _ in positions) + " |",
    ]
    for (scene, direction), g in memory.groupby(["scene", "direction"], sort=True):
        cells = []
        for k in positions:
            row = g[g["tap_in_step"] == k]
            cells.append(
                "–"
                if row.empty
                else f"{1e3 * row['mean'].iloc[0]:+.2f} ± {1e3 * row['sem'].iloc[0]:.2f}"
            )
        s = share.loc[(scene, direction)]
        lines.append(
            f"| {scene} | {direction} | {int(s.steps)} | {s.two_cycle:.0%} | "
            f"{s.one_packing:.0%} | " + " | ".join(cells) + " |"
        )
    return "\n".join(lines) + "\n"
