"""Data dictionary of the tables the workflow writes: every column's unit and meaning.

`results/<run>/taps.parquet` (one row per tap), `steps.parquet` (one row per ramp Gamma step of a
chain) and `timings.parquet` (engine cost per tap). Reduced units: disk diameter sigma = 1,
gravity g = 1, time in sqrt(sigma/g); volumes are 2D areas (sigma^2). The unit "" marks a
dimensionless number, a count or a label.

`with_field_metadata` attaches each column's `unit` and `description` to a pyarrow table as field
metadata (kept by parquet); `page()` is docs/data.md (`python -m tapcolumn.columns >
docs/data.md`), which a test keeps equal to this module.
"""

from __future__ import annotations

import textwrap
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import pyarrow as pa


@dataclass(frozen=True)
class Column:
    """Unit ("" for dimensionless numbers, counts and labels) and meaning of one column."""

    unit: str
    description: str


SIGMA = "sigma"
AREA = "sigma^2"
TIME = "sqrt(sigma/g)"
ENERGY = "M g sigma"
CPU = "CPU s"

# columns shared by several tables, described once
_RUN = Column("", "Name of the run (config key `run`); the tables live in results/<run>/.")
_SCENE = Column("", "Scene name, `H<H>_N<N>_mu<mu>`, e.g. `H1.846_N24_mu0.5`.")
_H = Column(SIGMA, "Channel width H, 1 < H < 1 + sqrt(3/4).")
_N = Column("", "Number of disks in the column.")
_MU = Column("", "Coulomb friction coefficient of disk-disk and disk-wall contacts.")
_FRICTIONAL = Column(
    "", "mu >= 1e-4: the deck has tangential (Hertz-Mindlin) forces; below, mu is treated as 0."
)
_KIND = Column("", "Chain kind: `ramp`, or `steady-G<Gamma>` for a steady-state chain.")
_INSTANCE = Column("", "Independent replica of the chain (its own initial pour), 0-based.")
_CYCLE = Column("", "Down-and-up ramp cycle, 0-based; -1 for a steady-state chain.")
_STEP = Column(
    "",
    "Gamma step of the chain's schedule, 0-based and counted over all cycles (0 for a "
    "steady-state chain).",
)
_DIRECTION = Column("", "Ramp direction of the step: `down`, `up`, or `steady`.")
_GAMMA_NOMINAL = Column("", "Tap intensity Gamma of the schedule (before any `gamma_jitter`).")
_TAP = Column("", "Tap index within its chain, 0-based, continuing across segments.")
_GAMMA = Column(
    "",
    "Applied tap intensity Gamma: the kick's take-off velocity v0 / sqrt(sigma g), or the sine "
    "tap's peak base acceleration / g; equals gamma_nominal unless the scene sets gamma_jitter.",
)
_STEPS = Column("", "Engine time steps of the tap: flight, landing and settling.")

TAPS: dict[str, Column] = {
    "scene": _SCENE,
    "H": _H,
    "N": _N,
    "mu": _MU,
    "preset": Column("", "Accuracy preset of the run (config key `preset`), e.g. `fast`."),
    "tap": _TAP,
    "gamma": _GAMMA,
    "phi": Column(
        "",
        "Packing fraction N (pi/4) / V of the settled column; phi_rigid or phi_measured as "
        "config key `analysis.volume` says (default rigid).",
    ),
    "V": Column(AREA, "Volume of the settled column behind `phi`: V_rigid or V_measured."),
    "phi_measured": Column("", "Packing fraction N (pi/4) / V_measured of the soft disks."),
    "V_measured": Column(
        AREA,
        "Soft-contact column volume H (1 + y_top - y_bottom) from the settled disk centres, "
        "overlaps included.",
    ),
    "phi_rigid": Column("", "Packing fraction N (pi/4) / V_rigid, the rigid-limit phi."),
    "V_rigid": Column(
        AREA,
        "Volume H (1 + sum of gaps) of the same packing with the soft-contact overlaps removed "
        "geometrically (disks pressed into a wall put back on it, touching pairs moved apart to "
        "exactly sigma).",
    ),
    "n_stacked": Column(
        "", "Overlap-free vertical gaps nearer 1 (stacked) than sqrt((2 - H) H) (zigzag)."
    ),
    "max_gap": Column(
        SIGMA,
        "Largest overlap-free vertical centre gap; above 1 it marks a void under disks jammed "
        "between the walls by friction.",
    ),
    "gap_code": Column(
        "",
        "One letter per overlap-free vertical gap, bottom to top (N - 1 letters): `z` zigzag "
        "sqrt((2 - H) H), `s` stacked 1, `x` neither (tolerance 1e-3 sigma).",
    ),
    "on_model": Column("", "The gap code has no `x`: the packing is a state of the exact model."),
    "settle_time": Column(
        TIME,
        "Time from the landing (the end of the kick's flight or of the sine pulse) to the settle "
        "check that found the column at rest: checks x settle_check_steps x dt.",
    ),
    "sleeps": Column(
        "",
        "Times the column was put to rest during the tap (velocities and spins set to zero; "
        "frictional scenes, preset keys sleep_after, sleep_time, sleep_ke).",
    ),
    "steps": _STEPS,
    "pair_overlap": Column(
        SIGMA, "Largest settled overlap 1 - |r_i - r_j| of vertically consecutive disks."
    ),
    "wall_overlap": Column(
        SIGMA, "Largest settled penetration of a disk into a side wall or the base."
    ),
    "max_overlap": Column(
        SIGMA,
        "Largest pair or wall overlap during the whole tap from the overlap monitor; NaN unless "
        "it ran (`tapcolumn tap --monitor-overlap`, tests and benchmarks only).",
    ),
    "ke_max": Column(
        ENERGY,
        "Largest disk kinetic energy at the check that ended the settling; below settle_ke x m g "
        "sigma, with m = material.total_mass / N the disk mass.",
    ),
    "order_ok": Column(
        "", "The disks kept their bottom-to-top order (for H < 2 a swap is tunnelling)."
    ),
    "heights": Column(
        SIGMA,
        "Settled disk centre heights above the base, bottom to top (a list of N; in "
        "taps_lists.parquet).",
    ),
    "xs": Column(
        SIGMA,
        "Settled horizontal disk centre positions from the left wall, in the order of `heights` "
        "(in taps_lists.parquet).",
    ),
    "run": _RUN,
    "protocol": Column("", "`ramp` or `steady` (the chain's protocol)."),
    "kind": _KIND,
    "frictional": _FRICTIONAL,
    "instance": _INSTANCE,
    "segment": Column(
        "",
        "Engine segment of the chain that ran the tap (protocol.taps_per_job taps each), 0-based.",
    ),
    "cycle": _CYCLE,
    "step": _STEP,
    "direction": _DIRECTION,
    "gamma_nominal": _GAMMA_NOMINAL,
}

STEPS: dict[str, Column] = {
    "run": _RUN,
    "scene": _SCENE,
    "H": _H,
    "N": _N,
    "mu": _MU,
    "frictional": _FRICTIONAL,
    "instance": _INSTANCE,
    "cycle": _CYCLE,
    "step": _STEP,
    "direction": _DIRECTION,
    "gamma_nominal": _GAMMA_NOMINAL,
    "n": Column(
        "", "Taps averaged: the step's last analysis.taps_averaged (else protocol's) taps."
    ),
    "gamma": Column("", "Mean applied tap intensity Gamma of those taps."),
    "phi_mean": Column("", "Mean packing fraction `phi` of those taps."),
    "phi_sem": Column(
        "",
        "Standard error of phi_mean, std (ddof = 1) / sqrt(n), treating the taps as independent "
        "(see phi_autocorr1).",
    ),
    "V_mean": Column(AREA, "Mean volume `V` of those taps."),
    "V_var": Column("sigma^4", "Variance sigma_V^2 of `V` over those taps (ddof = 1)."),
    "n_distinct": Column(
        "",
        "Distinct packings among those taps: distinct gap codes for frictionless on-model taps, "
        "distinct V rounded to 1e-3 sigma^2 otherwise.",
    ),
    "phi_autocorr1": Column(
        "",
        "Lag-1 autocorrelation of phi in tap order, sum (phi_t - m)(phi_t+1 - m) / sum "
        "(phi_t - m)^2; NaN with fewer than 3 taps or constant phi.",
    ),
}

TIMINGS: dict[str, Column] = {
    "scene": _SCENE,
    "kind": _KIND,
    "instance": _INSTANCE,
    "tap": _TAP,
    "gamma": _GAMMA,
    "steps": _STEPS,
    "cpu_seconds": Column(
        CPU,
        "Engine loop time of the tap, scaled to the engine process's own CPU time (a loaded "
        "machine does not inflate it; start-up is no tap's). Varies run to run, hence kept out "
        "of taps.parquet.",
    ),
}

TABLES: dict[str, dict[str, Column]] = {
    "taps.parquet": TAPS,
    "steps.parquet": STEPS,
    "timings.parquet": TIMINGS,
}

_ABOUT = {
    "taps.parquet": "One row per tap of every chain, sorted by protocol, scene, kind, instance "
    "and tap; byte-identical when the same config and seed run again. A parquet dataset: the "
    "directory `taps.parquet/` holds one file per partition, "
    "`<protocol>/<scene>/<kind>/part-0.parquet`, with one row group per chain (instance), in "
    "that order; the list columns `heights` and `xs` live in a second dataset of the same "
    "layout, `taps_lists.parquet/`, beside the keys protocol, scene, kind, instance and tap, so "
    "a reader of the scalar columns never decodes them. Read them with "
    "`tapcolumn.tables.read_taps(path, columns, rows, lists=...)` (only the partitions that "
    "can match `rows` are opened, and list columns only for the rows read) or any parquet "
    "reader (`pandas.read_parquet('taps.parquet')` gives every scalar column, its rows in the "
    "reader's file order).",
    "steps.parquet": "One row per ramp Gamma step of every chain: statistics of the step's last "
    "`analysis.taps_averaged` (else `protocol.taps_averaged`) taps "
    "(`analysis.steps.aggregate_steps`); steady-state chains "
    "have no rows here.",
    "timings.parquet": "Engine cost of every tap, kept apart from taps.parquet because it "
    "varies from run to run.",
}


def table_columns(name: str) -> dict[str, Column]:
    """The dictionary of table `name` (`taps`, `taps.parquet`, ...)."""
    key = name if name.endswith(".parquet") else f"{name}.parquet"
    if key not in TABLES:
        raise ValueError(f"table {name!r} is not documented (known: {', '.join(TABLES)})")
    return TABLES[key]


def undocumented(columns: list[str], name: str) -> list[str]:
    """The columns of a table `name` that the dictionary does not describe."""
    known = table_columns(name)
    return [c for c in columns if c not in known]


def with_field_metadata(table: pa.Table, name: str) -> pa.Table:
    """`table` with `unit` and `description` of every column as pyarrow field metadata.

    Field metadata a column already has is kept (the dictionary's keys win); raises ValueError
    naming every column the dictionary of `name` lacks.
    """
    import pyarrow as pa

    known = table_columns(name)
    missing = undocumented(table.column_names, name)
    if missing:
        raise ValueError(
            f"{name}: column(s) {', '.join(repr(c) for c in missing)} missing from the data "
            "dictionary (tapcolumn/columns.py)"
        )
    fields = []
    for field in table.schema:
        col = known[field.name]
        meta = dict(field.metadata or {})
        meta[b"unit"] = col.unit.encode()
        meta[b"description"] = col.description.encode()
        fields.append(field.with_metadata(meta))
    schema = pa.schema(fields, metadata=table.schema.metadata)
    return pa.Table.from_arrays(table.columns, schema=schema)


def markdown(name: str) -> str:
    """The markdown section of table `name`: what a row is and a column / unit / meaning table."""
    key = name if name.endswith(".parquet") else f"{name}.parquet"
    rows = [
        f"| `{col}` | {c.unit} | {c.description.replace('|', '&#124;')} |"
        for col, c in table_columns(key).items()
    ]
    head = ["| column | unit | meaning |", "| --- | --- | --- |"]
    about = textwrap.fill(_ABOUT[key], width=100, break_on_hyphens=False)
    return "\n".join([f"## `{key}`", "", about, "", *head, *rows, ""])


def page() -> str:
    """docs/data.md: the data dictionary of every table the workflow writes."""
    intro = f"""# Data dictionary

<!-- generated by `python -m tapcolumn.columns > docs/data.md` from tapcolumn/columns.py;
tests/test_columns.py checks this page equals it and that every column is documented -->

The tables of a run, under `results/<run>/`. Reduced units: the disk diameter sigma = 1 and
gravity g = 1, so lengths are in `{SIGMA}`, volumes (2D areas) in `{AREA}`, times in
`{TIME}`; `{ENERGY}` is an energy with M the config's unit of mass (`material.total_mass`
is in it; a disk weighs m = total_mass / N, 1 at N = 24 with the default 24); `{CPU}` is
seconds of CPU. An empty unit marks a dimensionless number, a count or a label. Gamma is
dimensionless: a take-off velocity in sqrt(sigma g) for the kick tap, a peak acceleration in g
for the sine tap.

`tapcolumn.columns.with_field_metadata(table, name)` attaches each column's `unit` and
`description` to a pyarrow table as field metadata, which parquet keeps; every file of the taps
datasets carries it. `tapcolumn tables` builds them one chain at a time (bounded memory at any
scale); `tapcolumn compare-tables A B` compares two tables or datasets, metadata aside.
"""
    return "\n".join([intro, *(markdown(name) for name in TABLES)]).rstrip("\n") + "\n"


if __name__ == "__main__":
    print(page(), end="")
