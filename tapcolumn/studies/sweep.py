"""Which pours a (setting, cell) still needs, decided from its cached rows alone (no engine).

`walk` replays a pour plan over the cache: a fixed plan takes seeds in order until `count`
pours (with `replace`, until `count` pours ran through); an adaptive plan takes rounds of
`round` seeds and stops at the first round boundary where the standard error of the mean of
`of` over the pours that ran through is <= target_sem (after >= min of them), or at `max` pours,
failed ones included. Because the decision is a pure function of the cache, a job killed in the
middle of a round resumes exactly where it stopped, and a finished cell asks for nothing.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import pandas as pd

from analysis.pour_stats import sem
from tapcolumn.studies.spec import CellSpec, StudyError


@dataclass(frozen=True)
class Walk:
    selected: pd.DataFrame  # the cached rows the plan uses, in the order of their seeds
    pending: list[int] = field(default_factory=list)  # seeds to run next; empty: complete

    @property
    def complete(self) -> bool:
        return not self.pending


def _failed(row: pd.Series) -> bool:
    failure = row.get("failure", "")
    return isinstance(failure, str) and failure != ""


def walk(spec: CellSpec, rows: pd.DataFrame) -> Walk:
    """The rows of `rows` (one per seed) that spec's plan uses, and the seeds it needs next.

    Raises StudyError when the used rows hold more failed pours than spec.failures allows.
    """
    plan, failures = spec.pours, spec.failures
    by_seed = {int(r.seed): r for _, r in rows.iterrows()} if len(rows) else {}
    used: list[pd.Series] = []
    pending: list[int] = []
    k = 0

    def take(seed: int) -> None:
        if seed in by_seed:
            used.append(by_seed[seed])
            bad = [r for r in used if _failed(r)]
            if len(bad) > failures.allowed:
                last = bad[-1]
                raise StudyError(
                    f"{spec.label()}: {len(bad)} failed pours (failures.allowed = "
                    f"{failures.allowed}); seed {int(last.seed)}: {last.failure}"
                )
        else:
            pending.append(seed)

    if not plan.adaptive:
        while True:
            ran_through = sum(not _failed(r) for r in used) + len(pending)
            enough = ran_through if failures.replace else len(used) + len(pending)
            if enough >= plan.count:
                break
            take(plan.seed(k))
            k += 1
    else:
        while not pending:
            values = [r[plan.of] for r in used if not _failed(r)]
            if len(used) >= plan.max:
                break
            if len(values) >= plan.min and sem(values) <= plan.target_sem:
                break
            for _ in range(min(plan.round, plan.max - len(used))):
                take(plan.seed(k))
                k += 1
    selected = pd.DataFrame(used).reset_index(drop=True) if used else rows.iloc[0:0]
    return Walk(selected=selected, pending=pending)
