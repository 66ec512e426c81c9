"""A study as data: the config file (workflow/schemas/studies.schema.yaml) turned into cell specs.

A study is settings x cells x pours. A *setting* is what is compared (preset knobs such as
youngs_modulus or dt_fraction, the engine, a scene knob such as wall_mu), a *cell* where it is
compared (H, N, mu, Gamma, ...), a *pour* one fresh column (seed p, the same pour at every
setting) tapped `taps` times. One `CellSpec` holds everything the job of one (setting, cell)
needs, so the job reads one small file and the workflow reruns only the cells whose spec changed.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import jsonschema

from tapcolumn import config as cfg
from tapcolumn.errors import TapcolumnError

REPO = cfg.REPO
SCHEMA_PATH = REPO / "workflow" / "schemas" / "studies.schema.yaml"
DEFAULT_PATH = REPO / "config" / "studies.yaml"
STUDIES_DIR = "results/studies"
# the keys a setting may carry besides knobs
SETTING_KEYS = ("pours", "only", "gamma_max")
OWN_GAMMA = "own"  # gamma_max: the time step from each cell's own Gamma
# the short labels of knobs in cell and setting names (others keep their own name)
LABELS = {"gamma": "G", "gamma_jitter": "eps", "disk_mass": "m", "youngs_modulus": "E"}
NAME_ORDER = ("H", "N", "mu", "gamma")  # a cell's name starts with these knobs, in this order
REQUIRED = ("H", "mu", "gamma")  # every run needs these knobs


class StudyError(TapcolumnError):
    """A bad study config or cache, as one line naming the file and the field."""


@dataclass(frozen=True)
class PourPlan:
    """Which seeds a (setting, cell) runs: a fixed count, or rounds until a target s.e."""

    first_seed: int = 1
    seed_step: int = 1
    count: int | None = None
    target_sem: float | None = None
    of: str = "phi_rigid_mean"
    min: int = 20
    max: int | None = None
    round: int = 20

    @property
    def adaptive(self) -> bool:
        return self.target_sem is not None

    def seed(self, k: int) -> int:
        """Seed of pour k (k = 0, 1, ...)."""
        return self.first_seed + self.seed_step * k


@dataclass(frozen=True)
class Failures:
    allowed: int = 0
    replace: bool = False


@dataclass(frozen=True)
class CellSpec:
    """One (study, setting, cell): its knobs resolved against the base config, and its plan."""

    study: str
    setting: str
    cell: str
    knobs: dict[str, Any]  # defaults, setting and cell knobs merged (as given)
    preset: dict[str, Any]  # the preset the runs use: base preset + the preset knobs
    material: dict[str, Any]  # the base config's material
    gamma_max: float
    taps: int
    transient: int
    pours: PourPlan
    failures: Failures = field(default_factory=Failures)
    keep_failed: bool = True
    # engine box2d: its solver choices, the base config's box2d section with the knob's keys
    # over it ({} for the deck engines)
    box2d: dict[str, Any] = field(default_factory=dict)
    # gamma_max own: dt from the largest of each pour's own taps (gamma_max holds the cell's
    # nominal Gamma); absent from the spec's text and fingerprint when off, so the cells of
    # studies written before it keep theirs
    gamma_own: bool = False

    def fingerprint(self) -> str:
        """Hash of everything a pour's result depends on besides its seed (not the pour plan):
        a cached row with another fingerprint was made by another physics and is refused."""
        physics = {
            "knobs": self.knobs,
            "preset": self.preset,
            "material": self.material,
            "gamma_max": self.gamma_max,
            "taps": self.taps,
            "transient": self.transient,
        }
        if self.box2d:  # only box2d cells have one: the deck engines' fingerprints are unchanged
            physics["box2d"] = self.box2d
        if self.gamma_own:  # with jitter, dt differs pour by pour from a fixed gamma_max's
            physics["gamma_own"] = True
        text = json.dumps(physics, sort_keys=True, default=float)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def label(self) -> str:
        return f"study {self.study}, setting {self.setting}, cell {self.cell}"

    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        if not self.gamma_own:
            del data["gamma_own"]
        return data

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> CellSpec:
        data = dict(data)
        data["pours"] = PourPlan(**data["pours"])
        data["failures"] = Failures(**data.get("failures", {}))
        return cls(**data)


@dataclass(frozen=True)
class Study:
    name: str
    description: str
    settings: tuple[str, ...]
    cells: tuple[CellSpec, ...]  # every (setting, cell) of the study, settings first
    base_preset: dict[str, Any]  # the preset the stiffness sweep is defined against
    resources: dict[str, int]
    volume: str = "measured"  # which volume the summary's phi and sigma_V^2 use

    def cell(self, setting: str, cell: str) -> CellSpec:
        for spec in self.cells:
            if spec.setting == setting and spec.cell == cell:
                return spec
        raise StudyError(f"study {self.name}: no cell {cell!r} of setting {setting!r}")


def load_schema() -> dict[str, Any]:
    return cfg.read_yaml(SCHEMA_PATH)


_Validator = cfg.FillingValidator


def _path(parts: Iterable[Any]) -> str:
    out = ""
    for part in parts:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "(top level)"


def _check(instance: Any, schema: Mapping[str, Any], source: str, where: str = "") -> None:
    """Validate (filling defaults); StudyError `<source>: <field> ...` on the first violation."""
    errors = list(_Validator(schema).iter_errors(instance))
    if errors:
        best = jsonschema.exceptions.best_match(errors)
        field_ = _path(best.absolute_path)
        field_ = f"{where}.{field_}" if where and best.absolute_path else (where or field_)
        value = "" if isinstance(best.instance, dict | list) else f" = {best.instance!r}"
        raise StudyError(f"{source}: {field_}{value}: {best.message.splitlines()[0]}")


def knob_names(schema: Mapping[str, Any]) -> list[str]:
    return list(schema["$defs"]["knobs"]["properties"])


def format_value(value: Any) -> str:
    return f"{value:.6g}" if isinstance(value, int | float) else str(value)


def name_of(knobs: Mapping[str, Any]) -> str:
    """Path-safe name of a set of knobs, e.g. H1.846_mu0.5_G3 (formatted once, so paths match)."""
    keys = [k for k in NAME_ORDER if k in knobs] + sorted(k for k in knobs if k not in NAME_ORDER)
    return "_".join(f"{LABELS.get(k, k)}{format_value(knobs[k])}" for k in keys)


GRID_KEYS = ("pours",)  # the keys a cell grid may carry besides knobs


def expand_grids(grids: list[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The cells of a list of grids: per grid the product of its lists, in order, deduplicated."""
    return [cell for cell, _ in expand_grids_with_pours(grids)]


def expand_grids_with_pours(
    grids: list[Mapping[str, Any]],
) -> list[tuple[dict[str, Any], dict[str, Any]]]:
    """(cell, its grid's pour-plan overrides) of every cell; a cell listed twice keeps the first."""
    cells: list[tuple[dict[str, Any], dict[str, Any]]] = []
    for grid in grids:
        knobs = {k: v for k, v in grid.items() if k not in GRID_KEYS}
        keys = list(knobs)
        values = [v if isinstance(v, list) else [v] for v in knobs.values()]
        for combo in itertools.product(*values):
            cell = dict(zip(keys, combo, strict=True))
            if all(cell != c for c, _ in cells):
                cells.append((cell, dict(grid.get("pours", {}))))
    return cells


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, int | float) and isinstance(b, int | float):
        return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=0.0)
    return a == b


def _selected(cell: Mapping[str, Any], only: Mapping[str, list[Any]]) -> bool:
    return all(any(_same(cell.get(k), v) for v in allowed) for k, allowed in only.items())


def _plan(raw: Mapping[str, Any], where: str) -> PourPlan:
    plan = PourPlan(**raw)
    if (plan.count is None) == (plan.target_sem is None):
        raise StudyError(f"{where}: give either count (a fixed plan) or target_sem (adaptive)")
    if plan.adaptive:
        if plan.max is None:
            raise StudyError(f"{where}: an adaptive plan (target_sem) needs max")
        if plan.min > plan.max:
            raise StudyError(f"{where}: min = {plan.min} must be <= max = {plan.max}")
    return plan


def base_of(path: Path, source: str) -> dict[str, Any]:
    """The base config's material, presets, default preset, engine and box2d section."""
    try:
        base = cfg.load(path)
    except cfg.ConfigError as exc:
        raise StudyError(f"{source}: base_config: {exc}") from None
    return {k: base[k] for k in ("material", "presets", "preset", "engine", "box2d")}


def build_study(
    name: str,
    raw: dict[str, Any],
    source: str,
    root: Path,
    schema: Mapping[str, Any],
    bases: dict[Path, dict[str, Any]] | None = None,
) -> Study:
    """The CellSpecs of one validated study entry (`bases`: base configs already read)."""
    where = f"studies.{name}"
    base_path = Path(raw["base_config"])
    base_path = base_path if base_path.is_absolute() else root / base_path
    bases = {} if bases is None else bases
    if base_path not in bases:
        bases[base_path] = base_of(base_path, source)
    base = copy.deepcopy(bases[base_path])
    knobs_schema = {"$defs": schema["$defs"], "$ref": "#/$defs/knobs"}
    knobs_schema["unevaluatedProperties"] = False
    pours_schema = {"$defs": schema["$defs"], "$ref": "#/$defs/pours"}
    allowed = set(knob_names(schema))
    if raw["transient"] >= raw["taps"]:
        raise StudyError(
            f"{source}: {where}.transient = {raw['transient']} must be < taps = {raw['taps']}"
        )
    expanded = expand_grids_with_pours(raw["cells"])
    cells = [c for c, _ in expanded]
    for i, grid in enumerate(raw["cells"]):
        unknown = sorted(set(grid) - allowed - set(GRID_KEYS))
        if unknown:
            raise StudyError(
                f"{source}: {where}.cells[{i}]: unknown knob {unknown[0]!r} "
                f"(knobs: {', '.join(sorted(allowed))})"
            )
    names = [name_of(c) for c in cells]
    for cell, cell_name in zip(cells, names, strict=True):
        _check(cell, knobs_schema, source, f"{where}.cells ({cell_name})")
    specs = []
    for setting, entry in raw["settings"].items():
        knobs = {k: v for k, v in entry.items() if k not in SETTING_KEYS}
        clash = sorted(set(knobs) & {k for c in cells for k in c})
        if clash:
            raise StudyError(
                f"{source}: {where}.settings.{setting}: knob {clash[0]!r} is also a cell knob "
                "(a knob is a setting's or a cell's, not both)"
            )
        unknown = sorted(set(entry.get("only", {})) - allowed)
        if unknown:
            raise StudyError(
                f"{source}: {where}.settings.{setting}.only: unknown knob {unknown[0]!r}"
            )
        merged = {"engine": base["engine"], "preset": base["preset"], **raw["defaults"], **knobs}
        solver = {}
        if "box2d" in merged:  # the defaults' and the setting's keys, one by one
            merged["box2d"] = {**raw["defaults"].get("box2d", {}), **knobs.get("box2d", {})}
            if merged["engine"] != "box2d":
                raise StudyError(
                    f"{source}: {where}.settings.{setting}: knob 'box2d' needs engine box2d "
                    f"(engine = {merged['engine']!r})"
                )
        if merged["engine"] == "box2d":
            solver = {**base["box2d"], **merged.get("box2d", {})}
        preset_name = merged["preset"]
        if preset_name not in base["presets"]:
            known = ", ".join(sorted(base["presets"]))
            raise StudyError(
                f"{source}: {where}.settings.{setting}: preset = {preset_name!r} is not a preset "
                f"of {raw['base_config']} (known: {known})"
            )
        preset_keys = set(base["presets"][preset_name])
        preset = {**base["presets"][preset_name]}
        preset.update({k: v for k, v in merged.items() if k in preset_keys})
        for (cell, grid_pours), cell_name in zip(expanded, names, strict=True):
            if not _selected({**merged, **cell}, entry.get("only", {})):
                continue
            plan_raw = {**raw["pours"], **grid_pours, **entry.get("pours", {})}
            _check(plan_raw, pours_schema, source, f"{where}.settings.{setting}.pours")
            plan = _plan(plan_raw, f"{source}: {where}.settings.{setting}.pours")
            missing = [k for k in REQUIRED if k not in {**merged, **cell}]
            if missing:
                raise StudyError(
                    f"{source}: {where}: cell {cell_name} of setting {setting} has no knob "
                    f"{missing[0]!r} (set it in defaults, the setting or the cells)"
                )
            gamma_max = entry.get("gamma_max", raw["gamma_max"])
            own = gamma_max == OWN_GAMMA
            specs.append(
                CellSpec(
                    study=name,
                    setting=setting,
                    cell=cell_name,
                    knobs={**merged, **cell},
                    preset=preset,
                    material=dict(base["material"]),
                    gamma_max=float({**merged, **cell}["gamma"] if own else gamma_max),
                    taps=raw["taps"],
                    transient=raw["transient"],
                    pours=plan,
                    failures=Failures(**raw["failures"]),
                    keep_failed=raw["keep_failed"],
                    box2d=dict(solver),
                    gamma_own=own,
                )
            )
    if len(set(names)) != len(names):
        dupe = next(n for n in names if names.count(n) > 1)
        raise StudyError(f"{source}: {where}.cells: cell {dupe} is listed twice")
    base_name = raw["defaults"].get("preset", base["preset"])
    return Study(
        name=name,
        description=raw["description"],
        settings=tuple(raw["settings"]),
        cells=tuple(specs),
        base_preset=dict(base["presets"][base_name]),
        resources=dict(raw["resources"]),
        volume=raw["volume"],
    )


def validate(
    raw: dict[str, Any], source: str = "studies config", root: Path = REPO
) -> dict[str, Study]:
    """The studies of a config mapping (validated in place, defaults filled)."""
    schema = load_schema()
    if not isinstance(raw, dict):
        raise StudyError(f"{source}: (top level) must be a mapping with the key 'studies'")
    _check(raw, schema, source)
    bases: dict[Path, dict[str, Any]] = {}
    return {
        name: build_study(name, entry, source, root, schema, bases)
        for name, entry in raw["studies"].items()
    }


def load(path: str | Path = DEFAULT_PATH, root: Path = REPO) -> dict[str, Study]:
    """The studies of a config file; StudyError names the file on any problem."""
    path = Path(path)
    try:
        raw = cfg.read_yaml(path)
    except FileNotFoundError:
        raise StudyError(f"{path}: no such studies config") from None
    except Exception as exc:  # noqa: BLE001 - any YAML error, as one line
        raise StudyError(f"{path}: not valid YAML ({type(exc).__name__})") from None
    return validate(raw, source=str(path), root=root)


def dump(data: Mapping[str, Any]) -> str:
    """A spec as text (JSON: exact floats, one canonical form, so unchanged specs keep mtimes)."""
    return json.dumps(data, sort_keys=True, indent=1, default=float) + "\n"


def read_cell(path: str | Path) -> CellSpec:
    try:
        return CellSpec.from_dict(json.loads(Path(path).read_text()))
    except FileNotFoundError:
        raise StudyError(f"{path}: no such cell spec") from None
    except (json.JSONDecodeError, TypeError, KeyError) as exc:
        raise StudyError(f"{path}: not a cell spec ({exc})") from None


def study_dir(study: str) -> str:
    return f"{STUDIES_DIR}/{study}"


def cell_spec_path(study: str, setting: str, cell: str) -> str:
    return f"{study_dir(study)}/specs/{setting}/{cell}.json"


def write_if_changed(path: str | Path, text: str) -> None:
    """Write text to path unless it already holds it (an unchanged spec keeps its mtime)."""
    target = Path(path)
    if not target.exists() or target.read_text() != text:
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(text)


def study_record(study: Study) -> dict[str, Any]:
    """What a study's summary needs besides its runs: settings, base preset, cells and plans."""
    return {
        "name": study.name,
        "description": study.description,
        "settings": list(study.settings),
        "base_preset": study.base_preset,
        "volume": study.volume,
        "cells": [spec.to_dict() for spec in study.cells],
    }


def write_specs(study: Study, root: str | Path = ".") -> None:
    """The study's spec files under root: one per (setting, cell), and the study's own."""
    root = Path(root)
    for spec in study.cells:
        write_if_changed(
            root / cell_spec_path(study.name, spec.setting, spec.cell), dump(spec.to_dict())
        )
    write_if_changed(root / study_dir(study.name) / "study.json", dump(study_record(study)))


def single_cell(
    knobs: Mapping[str, Any],
    taps: int,
    transient: int = 0,
    gamma_max: float | str = 20.0,
    base_config: str | Path = "config.yaml",
    name: str = "adhoc",
) -> CellSpec:
    """The spec of one ad hoc (setting, cell), validated like a study's: for one-off measurements
    and tests that run a few pours through the same seam (tapcolumn.studies.run)."""
    cell = {k: v for k, v in knobs.items() if k in REQUIRED}
    setting = {k: v for k, v in knobs.items() if k not in REQUIRED}
    raw = {
        "studies": {
            name: {
                "base_config": str(base_config),
                "gamma_max": gamma_max,
                "taps": taps,
                "transient": transient,
                "settings": {"setting": setting},
                "cells": [cell],
                "pours": {"count": 1},
            }
        }
    }
    return validate(raw, source=f"{name} run")[name].cells[0]
