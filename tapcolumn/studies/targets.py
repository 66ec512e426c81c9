"""What workflow/rules/studies.smk asks of the studies: the config, file names, spec files.

Kept out of the rule file so that it holds rules only. A cell's spec file is (re)written when
the rules ask for it and only if it changed, so a changed setting reruns exactly its cells.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from tapcolumn import config as cfg
from tapcolumn.studies import spec
from tapcolumn.studies.spec import Study, StudyError


def load(overrides: Mapping[str, Any] | None, root: Path) -> dict[str, Study]:
    """The studies of config/studies.yaml with `overrides` (a --configfile's `studies:`
    section) replacing the studies they name."""
    source = str(spec.DEFAULT_PATH) + (" + --configfile" if overrides else "")
    raw = cfg.read_yaml(spec.DEFAULT_PATH)
    raw["studies"].update(overrides or {})
    return spec.validate(raw, source=source, root=root)


def study(studies: Mapping[str, Study], name: str) -> Study:
    if name not in studies:
        raise StudyError(f"no study {name!r} (studies: {', '.join(studies)})")
    return studies[name]


def cell_spec(studies: Mapping[str, Study], name: str, setting: str, cell: str) -> str:
    """The spec file of one (setting, cell), written if it changed."""
    c = study(studies, name).cell(setting, cell)
    path = spec.cell_spec_path(name, setting, cell)
    spec.write_if_changed(path, spec.dump(c.to_dict()))
    return path


def cell_outputs(studies: Mapping[str, Study], name: str) -> list[str]:
    return [
        f"{spec.study_dir(name)}/cells/{c.setting}/{c.cell}.parquet"
        for c in study(studies, name).cells
    ]


def record(studies: Mapping[str, Study], name: str) -> str:
    """The study's study.json (what its summary reads besides the runs), written if changed."""
    path = f"{spec.study_dir(name)}/study.json"
    spec.write_if_changed(path, spec.dump(spec.study_record(study(studies, name))))
    return path
