"""Load and validate a tapcolumn config: one schema, one-line errors, physics cross-checks.

The schema (workflow/schemas/config.schema.yaml) is the single description of every key; this
module fills its defaults, turns the first violation into one line naming the field and the
allowed range, and derives what the schema cannot express (N and density per width).
"""

from __future__ import annotations

import copy
import math
import re
from pathlib import Path
from typing import Any

import jsonschema
import yaml

from analysis.bowles_ashwin import THETA_SMAX
from analysis.geometry import zigzag_gap
from tapcolumn.errors import TapcolumnError

REPO = Path(__file__).resolve().parent.parent
SCHEMA_PATH = REPO / "workflow" / "schemas" / "config.schema.yaml"

H_REF, N_REF = 1.846, 24  # the paper's widest channel and its column (Fig. 5: 24 disks)
FRICTIONLESS_MU = 1e-4  # below this no tangential model is emitted (paper's mu = 1e-5)


class ConfigError(TapcolumnError):
    """A config violation, always a single line naming the file and the field."""


class _Loader(yaml.SafeLoader):
    """SafeLoader that reads 1e6 and 2.0e7 as floats (YAML 1.2), not strings as PyYAML does."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"^[-+]?(?:[0-9][0-9_]*\.[0-9_]*(?:[eE][-+]?[0-9]+)?|\.[0-9_]+(?:[eE][-+]?[0-9]+)?"
        r"|[0-9][0-9_]*[eE][-+]?[0-9]+|\.inf|\.nan)$",
        re.IGNORECASE,
    ),
    list("-+0123456789."),
)


def read_yaml(path: str | Path) -> Any:
    with open(path) as fh:
        return yaml.load(fh, Loader=_Loader)  # noqa: S506 - SafeLoader subclass


def load_schema() -> dict[str, Any]:
    return read_yaml(SCHEMA_PATH)


def _field(path: Any) -> str:
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "(top level)"


def _describe(error: jsonschema.ValidationError) -> str:
    """One line for one schema violation: field, offending value, allowed range."""
    field = _field(error.absolute_path)
    kw, val = error.validator, error.validator_value
    inst = error.instance
    if kw == "additionalProperties":
        allowed = sorted(error.schema.get("properties", {}))
        extra = sorted(set(inst) - set(allowed)) if isinstance(inst, dict) else []
        where = f" in {field}" if error.absolute_path else ""
        hint = f" (allowed: {', '.join(allowed)})" if allowed else ""
        return f"unknown key {', '.join(repr(e) for e in extra)}{where}{hint}"
    if kw == "required":
        missing = [k for k in val if k not in inst]
        return f"{field}: missing required key {', '.join(repr(m) for m in missing)}"
    bounds = {
        "minimum": ">=",
        "maximum": "<=",
        "exclusiveMinimum": ">",
        "exclusiveMaximum": "<",
    }
    if kw in bounds:
        allowed = _range_text(error.schema)
        return f"{field} = {inst!r} is out of range: must be {allowed}"
    if kw == "type":
        return f"{field} = {inst!r} has the wrong type: must be {val}"
    if kw == "enum":
        return f"{field} = {inst!r} is not one of {', '.join(map(str, val))}"
    if kw == "minItems":
        return f"{field} needs at least {val} item(s)"
    if kw == "pattern":
        return f"{field} = {inst!r} must match {val}"
    return f"{field}: {error.message}"


def _range_text(schema: dict[str, Any]) -> str:
    lo = [(">=", schema["minimum"])] if "minimum" in schema else []
    lo += [(">", schema["exclusiveMinimum"])] if "exclusiveMinimum" in schema else []
    hi = [("<=", schema["maximum"])] if "maximum" in schema else []
    hi += [("<", schema["exclusiveMaximum"])] if "exclusiveMaximum" in schema else []
    parts = [f"{op} {_num(v)}" for op, v in lo + hi]
    return " and ".join(parts)


def _num(v: float) -> str:
    return f"{v:.6g}"


def _extend_with_defaults(cls: type) -> type:
    """A validator that also writes each property's schema default into the instance."""
    validate_props = cls.VALIDATORS["properties"]

    def set_defaults(validator, properties, instance, schema):  # noqa: ANN001
        if isinstance(instance, dict):
            for key, sub in properties.items():
                if "default" in sub and key not in instance:
                    instance[key] = copy.deepcopy(sub["default"])
        yield from validate_props(validator, properties, instance, schema)

    return jsonschema.validators.extend(cls, {"properties": set_defaults})


# JSON Schema 2020-12 validation that also fills each property's default (studies use it too)
FillingValidator = _extend_with_defaults(jsonschema.Draft202012Validator)


def validate(config: dict[str, Any], source: str = "config") -> dict[str, Any]:
    """Validate a config dict in place (filling defaults) and return it with derived fields.

    Raises ConfigError with one line `<source>: <field> ...` on the first violation.
    """
    schema = load_schema()
    builtin_presets = schema["properties"]["presets"]["default"]
    validator = FillingValidator(schema)
    errors = sorted(validator.iter_errors(config), key=lambda e: list(e.absolute_path))
    if errors:
        best = jsonschema.exceptions.best_match(errors)
        raise ConfigError(f"{source}: {_describe(best)}")
    # user presets extend the documented built-in ones instead of replacing them
    merged = {**builtin_presets, **config.get("presets", {})}
    config["presets"] = {name: {**preset_defaults(), **p} for name, p in merged.items()}
    _check_physics(config, source)
    config["scenes"] = [derive_scene(s, config) for s in config["scenes"]]
    names = [s["name"] for s in config["scenes"]]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise ConfigError(f"{source}: scenes: duplicate scene {dupes[0]} (same H, N, mu)")
    return config


def _check_physics(config: dict[str, Any], source: str) -> None:
    proto = config["protocol"]
    if config["preset"] not in config["presets"]:
        known = ", ".join(sorted(config["presets"]))
        raise ConfigError(
            f"{source}: preset = {config['preset']!r} is not defined (known: {known})"
        )
    if proto["gamma_min"] > proto["gamma_max"]:
        raise ConfigError(
            f"{source}: protocol.gamma_min = {proto['gamma_min']} must be <= "
            f"protocol.gamma_max = {proto['gamma_max']}"
        )
    if proto["taps_averaged"] > proto["taps_per_step"]:
        raise ConfigError(
            f"{source}: protocol.taps_averaged = {proto['taps_averaged']} must be <= "
            f"protocol.taps_per_step = {proto['taps_per_step']}"
        )
    averaged = config["analysis"].get("taps_averaged")
    if averaged is not None and averaged > proto["taps_per_step"]:
        raise ConfigError(
            f"{source}: analysis.taps_averaged = {averaged} must be <= "
            f"protocol.taps_per_step = {proto['taps_per_step']}"
        )
    for name, preset in config["presets"].items():
        if preset["sleep_ke"] < preset["settle_ke"]:
            raise ConfigError(
                f"{source}: presets.{name}.sleep_ke = {preset['sleep_ke']:g} must be >= "
                f"presets.{name}.settle_ke = {preset['settle_ke']:g}"
            )
    for i, scene in enumerate(config["scenes"]):
        if "wall_mu" in scene and scene["mu"] < FRICTIONLESS_MU:
            raise ConfigError(
                f"{source}: scenes[{i}].wall_mu = {scene['wall_mu']} needs a frictional scene "
                f"(mu >= {FRICTIONLESS_MU:g}; mu = {scene['mu']})"
            )
    scene_widths = {round(s["H"], 6) for s in config["scenes"]}
    for i, h in enumerate(config["steady"]["widths"]):
        if round(h, 6) not in scene_widths:
            raise ConfigError(
                f"{source}: steady.widths[{i}] = {h} has no scene (scene widths: "
                f"{', '.join(map(str, sorted(scene_widths)))})"
            )


def preset_defaults() -> dict[str, Any]:
    """The schema's defaults of the optional preset keys (for presets built in code)."""
    props = load_schema()["$defs"]["preset"]["properties"]
    return {k: v["default"] for k, v in props.items() if "default" in v}


def step_taps(config: dict[str, Any]) -> int:
    """How many of a ramp step's last taps the steps table averages: analysis.taps_averaged,
    else protocol.taps_averaged (a validated config)."""
    averaged = config.get("analysis", {}).get("taps_averaged")
    return int(config["protocol"]["taps_averaged"] if averaged is None else averaged)


def equal_height_n(h: float) -> int:
    """N that gives the column of the reference (H = 1.846, N = 24) the same height.

    Height 1 + (N - 1) <gap>, with the mean gap at the maximum-entropy fraction of stacked
    gaps theta* (analysis.bowles_ashwin.THETA_SMAX); gives 17, 18, 22, 24 for H = 1.28, 1.48,
    1.78, 1.846.
    """
    theta = THETA_SMAX

    def mean_gap(w: float) -> float:
        return zigzag_gap(w) * (1.0 - theta) + theta

    return max(2, round(1.0 + (N_REF - 1) * mean_gap(H_REF) / mean_gap(h)))


def scene_name(h: float, n: int, mu: float, wall_mu: float | None = None) -> str:
    """Stable path-safe name, formatted once so wildcards match exactly."""
    walls = "" if wall_mu is None or wall_mu == mu else f"_wallmu{wall_mu:.3g}"
    return f"H{h:.4g}_N{n}_mu{mu:.3g}{walls}"


def derive_scene(scene: dict[str, Any], config: dict[str, Any]) -> dict[str, Any]:
    """Fill N (equal height), restitution, density (equal total mass) and the name."""
    out = dict(scene)
    out.setdefault("N", equal_height_n(out["H"]))
    out.setdefault("restitution", config["material"]["restitution"])
    disk_area = math.pi * 0.25  # sigma = 1
    out["density"] = config["material"]["total_mass"] / (out["N"] * disk_area)
    out["frictional"] = out["mu"] >= FRICTIONLESS_MU
    out["name"] = scene_name(out["H"], out["N"], out["mu"], out.get("wall_mu"))
    return out


def load(path: str | Path) -> dict[str, Any]:
    """Read, validate and derive a config file; ConfigError names the file on any problem."""
    path = Path(path)
    try:
        raw = read_yaml(path)
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such config file") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark else ""
        raise ConfigError(f"{path}: not valid YAML{where}") from None
    if not isinstance(raw, dict):
        raise ConfigError(f"{path}: (top level) must be a mapping of keys")
    return validate(raw, source=str(path))


def scene_by_name(config: dict[str, Any], name: str) -> dict[str, Any]:
    for scene in config["scenes"]:
        if scene["name"] == name:
            return scene
    raise ConfigError(f"no scene named {name!r}")


def snapshot(raw: dict[str, Any], source: str = "config") -> dict[str, Any]:
    """The study as its jobs read it: `raw` validated, every default filled, scenes not derived.

    Loading it again (`validate`) gives the same study, so it is what a run keeps as its config.
    """
    filled = copy.deepcopy(raw)
    validate(copy.deepcopy(raw), source)  # the same checks and one-line errors as any config
    FillingValidator(load_schema()).validate(filled)  # fills the schema's defaults in place
    filled.setdefault("presets", {})
    return filled


def scene_share(filled: dict[str, Any], name: str) -> dict[str, Any]:
    """The part of a study snapshot that one scene's segments depend on, as a loadable config.

    Only that scene, the steady widths that are its own, the preset it runs with, and the box2d
    section when box2d is the engine; the analysis section (tables only) is left to its
    defaults, and the instance counts are left out (they choose chains, not their physics).
    Editing another scene leaves it unchanged, so Snakemake re-runs only the segments of the
    scene that changed.
    """
    study = validate(copy.deepcopy(filled))
    index = next((i for i, s in enumerate(study["scenes"]) if s["name"] == name), None)
    if index is None:
        raise ConfigError(f"no scene named {name!r}")
    scene = filled["scenes"][index]
    width = round(study["scenes"][index]["H"], 6)
    preset = filled["preset"]
    share = {
        key: copy.deepcopy(filled[key])
        for key in ("run", "engine", "preset", "material", "protocol", "steady", "outputs")
        if key in filled
    }
    # how the engine runs and which Gamma sets dt only when not the default: shares written
    # before the knob existed stay as they were, so adding it re-runs no finished segment
    for key, default in (
        ("engine_driver", "process"),
        ("driver_levers", []),
        ("time_step", "ceiling"),
    ):
        if filled.get(key, default) != default:
            share[key] = copy.deepcopy(filled[key])
    if filled.get("engine") == "box2d":  # the deck engines' segments do not read it
        share["box2d"] = copy.deepcopy(filled.get("box2d", {}))
    # how many instances a scene has is the workflow's business: instance k is the same chain
    # whatever the count, so adding instances adds chains and re-runs none
    share["protocol"].pop("instances", None)
    share["scenes"] = [
        {k: v for k, v in scene.items() if k not in ("instances", "engine_instances")}
    ]
    share["presets"] = {preset: study["presets"][preset]}
    share["steady"]["widths"] = [w for w in filled["steady"]["widths"] if round(w, 6) == width]
    return share


def dump(config: dict[str, Any]) -> str:
    """YAML text of a config, keys sorted, so equal configs give equal files."""
    return yaml.safe_dump(config, sort_keys=True)
