"""Synthetic taps tables with the columns of results/<run>/taps.parquet, for fast tests.

Frictionless taps are drawn from the exact model: M from ``canonical_pmf`` at a Gamma-dependent
lam_chi (largest near Gamma = 5, so mean phi(Gamma) has a minimum there), the arrangement uniform
among the stable ones with M stacked gaps (the flat measure holds by construction).  Frictional taps
use a different lam_chi and put one off-model gap ('x', between z and 1) into a third of the taps.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache

import numpy as np
import pandas as pd

from analysis import bowles_ashwin as ba
from analysis import ensemble_tests as et

RAMP_GAMMAS = (20.0, 15.0, 11.0, 8.0, 6.0, 5.0, 4.0, 3.0, 2.0, 1.2)
STEADY_GAMMAS = (1.9, 5.1, 14.4)
N_OF_H = {1.28: 17, 1.48: 20, 1.78: 23, 1.846: 24}


@lru_cache(maxsize=64)
def _arrangements(N: int, M: int) -> np.ndarray:
    return et.enumerate_arrangements(N, M)


def lam_chi_of_gamma(gamma: float, frictional: bool) -> float:
    """Compactivity (sigma^2) of the synthetic taps at tap intensity gamma."""
    peak = 0.55 if frictional else 0.45
    return 0.2 + peak * math.exp(-(math.log(gamma / 5.0) ** 2) / 0.6)


def _columns(
    rng: np.random.Generator, H: float, N: int, frictional: bool, lam_chi: float, size: int
) -> dict[str, list]:
    v = ba.sample_volumes(N, H, lam_chi, size, rng)
    m = et.state_index(v, N, H)
    z = ba.zigzag_gap(H)
    out: dict[str, list] = {k: [] for k in ("phi", "V", "n_stacked", "gap_code", "on_model")}
    out.update(heights=[], xs=[])
    for mm in m:
        arr = _arrangements(N, int(mm))
        stacked = arr[rng.integers(len(arr))]
        gaps = np.where(stacked, 1.0, z)
        code = np.where(stacked, "s", "z").astype("<U1")
        if frictional and rng.random() < 1 / 3:
            k = int(rng.choice(np.flatnonzero(~stacked)))
            gaps[k] = z + rng.uniform(0.1, 0.9) * (1.0 - z)
            code[k] = "x"
        heights = 0.5 + np.concatenate([[0.0], np.cumsum(gaps)])
        side = np.concatenate([[0], np.cumsum(~stacked)]) % 2  # zigzag gaps change wall
        V = H * (1.0 + gaps.sum())
        out["phi"].append(N * math.pi / 4.0 / V)
        out["V"].append(V)
        out["n_stacked"].append(int((np.abs(gaps - 1.0) < np.abs(gaps - z)).sum()))
        out["gap_code"].append("".join(code))
        out["on_model"].append("x" not in code)
        out["heights"].append(heights.tolist())
        out["xs"].append(np.where(side == 0, 0.5, H - 0.5).tolist())
    return out


def _scene(H: float, N: int, mu: float) -> str:
    return f"H{H:g}_N{N}_mu{mu:g}"


def synthetic_taps(
    seed: int = 0,
    widths: Sequence[float] = (1.48, 1.846),
    instances: int = 2,
    cycles: int = 2,
    taps_per_step: int = 8,
    ramp_gammas: Sequence[float] = RAMP_GAMMAS,
    steady_widths: Sequence[float] = (1.846,),
    steady_gammas: Sequence[float] = STEADY_GAMMAS,
    steady_taps: int = 150,
) -> pd.DataFrame:
    """Taps of down/up ramps (both frictions, each width) and steady chains, one row per tap."""
    rng = np.random.default_rng(seed)
    down = list(ramp_gammas)
    per_cycle = [(g, "down") for g in down] + [(g, "up") for g in reversed(down)]
    frames = []
    for H in widths:
        N = N_OF_H[H]
        for mu in (0.5, 1e-5):
            frictional = mu > 0.01
            for inst in range(instances):
                sched = [
                    (c, c * len(per_cycle) + j, d, g)
                    for c in range(cycles)
                    for j, (g, d) in enumerate(per_cycle)
                ]
                for cycle, step, direction, g in sched:
                    cols = _columns(
                        rng, H, N, frictional, lam_chi_of_gamma(g, frictional), taps_per_step
                    )
                    frames.append(
                        pd.DataFrame(
                            {
                                "protocol": "ramp",
                                "cycle": cycle,
                                "step": step,
                                "direction": direction,
                                "gamma_nominal": g,
                                "tap": step * taps_per_step + np.arange(taps_per_step),
                                **_meta(H, N, mu, inst, g, taps_per_step, rng),
                                **cols,
                            }
                        )
                    )
                if H not in steady_widths:
                    continue
                for g in steady_gammas:
                    cols = _columns(
                        rng, H, N, frictional, lam_chi_of_gamma(g, frictional), steady_taps
                    )
                    frames.append(
                        pd.DataFrame(
                            {
                                "protocol": "steady",
                                "cycle": -1,
                                "step": 0,
                                "direction": "steady",
                                "gamma_nominal": g,
                                "tap": np.arange(steady_taps),
                                **_meta(H, N, mu, inst, g, steady_taps, rng),
                                **cols,
                            }
                        )
                    )
    taps = pd.concat(frames, ignore_index=True)
    for col in ("cycle", "step", "tap", "N", "instance", "n_stacked"):
        taps[col] = taps[col].astype(np.int64)
    taps["on_model"] = taps["on_model"].astype(bool)
    taps["frictional"] = taps["frictional"].astype(bool)
    return taps


def _meta(
    H: float, N: int, mu: float, instance: int, gamma: float, size: int, rng: np.random.Generator
) -> dict[str, object]:
    return {
        "run": "synthetic",
        "scene": _scene(H, N, mu),
        "H": H,
        "N": N,
        "mu": mu,
        "frictional": mu > 0.01,
        "preset": "synthetic",
        "instance": instance,
        "gamma": gamma * (1.0 + 0.01 * rng.standard_normal(size)),
        "settle_time": 1.0,
        "steps": 1000,
        "pair_overlap": 0.0,
        "wall_overlap": 0.0,
        "max_overlap": 0.0,
        "ke_max": 0.0,
        "cpu_seconds": 0.01,
        "order_ok": True,
    }


def uniform_codes(N: int, M: int, size: int, rng: np.random.Generator) -> list[str]:
    """``size`` gap codes drawn uniformly from the stable arrangements with M stacked gaps."""
    arr = _arrangements(N, M)
    rows = arr[rng.integers(len(arr), size=size)]
    return ["".join("s" if b else "z" for b in r) for r in rows]


def bottom_biased_codes(
    N: int, M: int, size: int, rng: np.random.Generator, strength: float = 0.15
) -> list[str]:
    """Stable arrangements with M stacked gaps weighted by exp(-strength * sum of positions)."""
    arr = _arrangements(N, M)
    score = (arr * np.arange(N - 1)).sum(axis=1)
    w = np.exp(-strength * (score - score.min()))
    rows = arr[rng.choice(len(arr), size=size, p=w / w.sum())]
    return ["".join("s" if b else "z" for b in r) for r in rows]


# -- segment tables: what `tapcolumn segment` writes, for the tables stage without an engine ------

SEGMENT_COLUMNS = (
    *("scene", "H", "N", "mu", "preset", "tap", "gamma", "phi", "V", "phi_rigid", "V_rigid"),
    *("n_stacked", "max_gap", "gap_code", "on_model", "settle_time", "sleeps", "steps"),
    *("pair_overlap", "wall_overlap", "max_overlap", "ke_max", "cpu_seconds", "order_ok"),
    *("heights", "xs", "run", "protocol", "kind", "frictional", "instance", "segment"),
    *("cycle", "step", "direction", "gamma_nominal"),
)
"""The columns of a segment's taps.parquet, in its order (tapcolumn.chain.Segment.chain_columns)."""


@lru_cache(maxsize=16)
def _schedule(kind: str, protocol_items: tuple, steady_items: tuple) -> pd.DataFrame:
    from tapcolumn import protocol

    config = {"protocol": dict(protocol_items), "steady": dict(steady_items)}
    return protocol.schedule(kind, config)


def segment_table(config: dict, scene: dict, kind: str, instance: int, segment: int):
    """A synthetic segment table (pyarrow) with the real one's columns and types, vectorised.

    Gaps are stacked (1) or zigzag (sqrt((2 - H) H)) with a Gamma-dependent probability, so
    phi, V, gap_code, n_stacked, heights and xs agree with each other as the engine's do; soft
    volumes are 1e-3 sigma^2 per disk below the rigid ones. Deterministic in its arguments.
    """
    import zlib

    import pyarrow as pa

    from tapcolumn import protocol

    per_job = config["protocol"]["taps_per_job"]
    full = _schedule(
        kind,
        tuple(sorted(config["protocol"].items())),
        tuple(sorted((k, v) for k, v in config["steady"].items() if not isinstance(v, list))),
    )
    sched = full.iloc[segment * per_job : (segment + 1) * per_job]
    n, H, N = len(sched), float(scene["H"]), int(scene["N"])
    name = scene["name"]
    rng = np.random.default_rng(zlib.crc32(f"{name}/{kind}/{instance}/{segment}".encode()))
    gamma_nominal = sched["gamma_nominal"].to_numpy(float)
    p_stacked = 0.15 + 0.3 * np.exp(-(np.log(gamma_nominal / 5.0) ** 2) / 0.6)
    stacked = rng.random((n, N - 1)) < p_stacked[:, None]
    z = ba.zigzag_gap(H)
    gaps = np.where(stacked, 1.0, z)
    heights = 0.5 + np.concatenate([np.zeros((n, 1)), np.cumsum(gaps, axis=1)], axis=1)
    side = np.concatenate([np.zeros((n, 1), int), np.cumsum(~stacked, axis=1)], axis=1) % 2
    xs = np.where(side == 0, 0.5, H - 0.5)
    V_rigid = H * (1.0 + gaps.sum(axis=1))
    V = V_rigid - 1e-3 * N
    code = np.where(stacked, ord("s"), ord("z")).astype(np.uint8)
    codes = pa.array(code.reshape(-1).view(f"S{N - 1}"), pa.binary()).cast(pa.large_string())
    offsets = pa.array(np.arange(n + 1, dtype=np.int32) * N)

    def lists(values: np.ndarray) -> pa.Array:
        return pa.ListArray.from_arrays(offsets, pa.array(values.reshape(-1)))

    frictional = bool(scene["frictional"])
    const = {
        "scene": name,
        "H": H,
        "N": N,
        "mu": float(scene["mu"]),
        "preset": config["preset"],
        "run": config["run"],
        "protocol": "ramp" if kind == protocol.RAMP else "steady",
        "kind": kind,
        "frictional": frictional,
        "instance": instance,
        "segment": segment,
    }
    cols = {
        "tap": sched["tap"].to_numpy(np.int64),
        "gamma": gamma_nominal,
        "phi": N * math.pi / 4.0 / V,
        "V": V,
        "phi_rigid": N * math.pi / 4.0 / V_rigid,
        "V_rigid": V_rigid,
        "n_stacked": stacked.sum(axis=1).astype(np.int64),
        "max_gap": gaps.max(axis=1),
        "gap_code": codes,
        "on_model": np.ones(n, bool),
        "settle_time": rng.uniform(1.0, 3.0, n),
        "sleeps": np.zeros(n, np.int64),
        "steps": rng.integers(20_000, 60_000, n).astype(np.int64),
        "pair_overlap": np.full(n, 1e-4),
        "wall_overlap": np.full(n, 1e-4),
        "max_overlap": np.full(n, np.nan),
        "ke_max": np.full(n, 1e-9),
        "cpu_seconds": rng.uniform(1.0, 2.0, n),
        "order_ok": np.ones(n, bool),
        "heights": lists(heights),
        "xs": lists(xs),
        "cycle": sched["cycle"].to_numpy(np.int64),
        "step": sched["step"].to_numpy(np.int64),
        "direction": pa.array(sched["direction"].to_numpy(str), pa.large_string()),
        "gamma_nominal": gamma_nominal,
    }
    arrays = []
    for col in SEGMENT_COLUMNS:
        if col in cols:
            value = cols[col]
            arrays.append(value if isinstance(value, pa.Array) else pa.array(value))
        else:
            value = const[col]
            kind_of = pa.large_string() if isinstance(value, str) else None
            arrays.append(pa.array([value] * n, kind_of))
    return pa.table(dict(zip(SEGMENT_COLUMNS, arrays, strict=True)))


def write_segment_tables(config: dict, results) -> int:
    """Write every segment table of a validated config under `results`; return the taps."""
    from pathlib import Path

    import pyarrow.parquet as pq

    from tapcolumn import layout

    scenes = {s["name"]: s for s in config["scenes"]}
    total = 0
    for c in layout.chains(config):
        for s in range(c.n_segments):
            table = segment_table(config, scenes[c.scene], c.kind, c.instance, s)
            path = layout.segment_dir(Path(results), c.scene, c.kind, c.instance, s)
            path.mkdir(parents=True, exist_ok=True)
            pq.write_table(table, path / layout.SEGMENT_TAPS)
            total += len(table)
    return total
