"""What workflow/rules/studies.smk asks of the studies: the config, file names, spec texts.

Kept out of the rule file so that it holds rules only. A cell's spec and a study's record are
rule outputs whose text is a rule parameter: a changed setting changes that text, and
Snakemake's params trigger reruns exactly its cells; a dry run writes nothing.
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


def cell_spec_text(studies: Mapping[str, Study], name: str, setting: str, cell: str) -> str:
    """The text of one (setting, cell)'s spec file."""
    return spec.dump(study(studies, name).cell(setting, cell).to_dict())


def cell_outputs(studies: Mapping[str, Study], name: str) -> list[str]:
    return [
        f"{spec.study_dir(name)}/cells/{c.setting}/{c.cell}.parquet"
        for c in study(studies, name).cells
    ]


def record_text(studies: Mapping[str, Study], name: str) -> str:
    """The text of the study's study.json (what its summary reads besides the runs)."""
    return spec.dump(spec.study_record(study(studies, name)))
