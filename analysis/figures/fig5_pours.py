"""Fig. 5 from independent pours: the fig5_pours study's V_rigid histograms, one row per setting
(engine), one panel per Gamma, drawn as Fig. 5 (analysis.figures.fig5_histograms' panels).

Reads the study's two tables (analysis.pour_canonical.steady_histograms and
steady_state_table): frictionless (red, filled) and frictional (black) fractions of kept taps per
bin, the canonical pmf at the frictionless ML lam_chi (blue, its jackknife s.e. over pours in the
legend), the allowed volumes V_M as squares on the axis.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from analysis import bowles_ashwin as ba
from analysis.figures.fig5_histograms import finish_panels, panels, volume_panel
from analysis.figures.style import save
from analysis.pour_canonical import FRICTIONLESS_MU


def _label(lam: float, se: float) -> str:
    err = rf" \pm {se:.3f}" if np.isfinite(se) else ""
    return rf"canonical, $\lambda\chi = {lam:.3f}{err}$"


def fig5_pours(hist: pd.DataFrame, table: pd.DataFrame, out: Path) -> list[Path]:
    """Draw the histograms of one (H, N) (the first of ``hist``); writes out.png and out.pdf
    (with no kept taps at all, a panel saying so)."""
    if hist.empty:
        fig, axes = panels(1, 1)
        axes[0, 0].text(0.5, 0.5, "no kept taps recorded", ha="center", va="center")
        return save(fig, Path(out))
    H, N = float(hist.H.iloc[0]), int(hist.N.iloc[0])
    hist = hist[np.isclose(hist.H, H) & (hist.N == N)]
    v_states = ba.allowed_states(N, H)["V"].to_numpy(float)
    first = hist[(hist.setting == hist.setting.iloc[0])]
    first = first[(first.mu == first.mu.iloc[0]) & (first.gamma == first.gamma.iloc[0])]
    edges = np.append(first.V_lo.to_numpy(float), first.V_hi.to_numpy(float)[-1])
    settings = list(dict.fromkeys(zip(hist.setting, hist.engine, strict=True)))
    gammas = sorted(hist.gamma.unique())
    fig, axes = panels(len(settings), len(gammas))
    top, k = 0.0, 0
    for i, (setting, _) in enumerate(settings):
        for j, g in enumerate(gammas):
            at = hist[(hist.setting == setting) & np.isclose(hist.gamma, g)]
            frictional = at.mu >= FRICTIONLESS_MU
            fractions = {
                f: at[frictional == f].sort_values("bin").fraction.to_numpy(float)
                for f in (False, True)
            }
            smooth = at[~frictional & at.canonical.notna()].sort_values("bin")
            fit = table[
                (table.setting == setting)
                & np.isclose(table.gamma, g)
                & (table.mu < FRICTIONLESS_MU)
                & np.isclose(table.H, H)
            ]
            line = None
            if len(smooth) and len(fit):
                text = _label(float(fit.lam_chi.iloc[0]), float(fit.lam_chi_se.iloc[0]))
                line = (smooth.V_M.to_numpy(float), smooth.canonical.to_numpy(float), text)
            tag = f"({chr(ord('a') + k)}) $\\Gamma = {g:g}$"
            top = max(top, volume_panel(axes[i, j], edges, v_states, fractions, line, tag))
            k += 1
    title = f"$H = {H:g}$, $N = {N}$: kept taps of independent pours"
    rows = [s if s == e else f"{e} {s}" for s, e in settings]
    return finish_panels(fig, axes, top, title, Path(out), rows)
