"""config/README.md from the config schema: every key with its type, range, default and meaning.

    python -m tapcolumn.schema_doc > config/README.md

The schema (workflow/schemas/config.schema.yaml) stays the one description of every key; this
page only lays it out next to the config files, and tests/test_columns.py keeps it current.
"""

from __future__ import annotations

import json
import textwrap
from typing import Any

from tapcolumn import config as cfg

_BOUNDS = (
    ("minimum", ">="),
    ("exclusiveMinimum", ">"),
    ("maximum", "<="),
    ("exclusiveMaximum", "<"),
)


def _resolve(node: dict[str, Any], schema: dict[str, Any]) -> dict[str, Any]:
    ref = node.get("$ref")
    if ref is None:
        return node
    if not ref.startswith("#/$defs/"):
        raise ValueError(f"schema: unsupported $ref {ref!r}")
    return schema["$defs"][ref.removeprefix("#/$defs/")]


def _number(value: Any) -> str:
    if isinstance(value, float):
        short = f"{value:g}"
        return short if float(short) == value else f"{value:.10g}"
    return str(value)


def _literal(value: Any) -> str:
    if isinstance(value, str):
        return value
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return _number(value)
    return json.dumps(value, separators=(", ", ": "))


def _type(node: dict[str, Any]) -> str:
    kind = node.get("type", "")
    if kind == "array" and "items" in node:
        inner = node["items"].get("type", "object" if "$ref" in node["items"] else "")
        return f"array of {inner}" if inner else "array"
    return str(kind)


def _range(node: dict[str, Any]) -> str:
    parts = [f"{op} {_number(node[k])}" for k, op in _BOUNDS if k in node]
    if "enum" in node:
        parts.append("one of " + ", ".join(f"`{_literal(v)}`" for v in node["enum"]))
    if "pattern" in node:
        parts.append(f"matches `{node['pattern']}`")
    if "minItems" in node:
        parts.append(f"at least {node['minItems']} item(s)")
    items = node.get("items", {})
    item_bounds = [f"{op} {_number(items[k])}" for k, op in _BOUNDS if k in items]
    if item_bounds:
        parts.append("each " + ", ".join(item_bounds))
    return ", ".join(parts)


def _default(node: dict[str, Any], name: str, required: set[str]) -> str:
    if "default" in node:
        value = node["default"]
        if isinstance(value, dict) and value and all(isinstance(v, dict) for v in value.values()):
            return "see below"
        if value == {}:
            return "(its keys' defaults)"
        return f"`{_literal(value)}`"
    return "required" if name in required else "optional"


def _text(description: str) -> str:
    return " ".join(description.split()).replace("|", "&#124;")


def _paragraph(description: str) -> str:
    return textwrap.fill(_text(description), width=100, break_on_hyphens=False)


def _rows(
    node: dict[str, Any], schema: dict[str, Any], prefix: str
) -> tuple[list[str], list[tuple[str, dict[str, Any]]]]:
    """Table rows of the keys of an object node, and the nested objects to lay out after it."""
    rows: list[str] = []
    nested: list[tuple[str, dict[str, Any]]] = []
    required = set(node.get("required", []))
    for name, sub in node.get("properties", {}).items():
        sub = _resolve(sub, schema)
        key = f"{prefix}{name}"
        rows.append(
            f"| `{key}` | {_type(sub)} | {_range(sub)} | {_default(sub, name, required)} | "
            f"{_text(sub.get('description', ''))} |"
        )
        if "properties" in sub:
            nested.append((key, sub))
        items = sub.get("items")
        if isinstance(items, dict) and "$ref" in items:
            nested.append((f"{key}[]", _resolve(items, schema)))
        extra = sub.get("additionalProperties")
        if isinstance(extra, dict) and "$ref" in extra:
            nested.append((f"{key}.<name>", _resolve(extra, schema)))
    return rows, nested


_HEAD = ["| key | type | range | default | description |", "| --- | --- | --- | --- | --- |"]


def _section(title: str, node: dict[str, Any], schema: dict[str, Any], prefix: str) -> list[str]:
    rows, nested = _rows(node, schema, prefix)
    out = [f"## {title}", ""]
    if node.get("description") and prefix:
        out += [_paragraph(node["description"]), ""]
    out += [*_HEAD, *rows, ""]
    for key, sub in nested:
        out += _section(f"`{key}`", sub, schema, f"{key}.")
    return out


def _presets_table(schema: dict[str, Any]) -> list[str]:
    presets = schema["properties"]["presets"]["default"]
    props = schema["$defs"]["preset"]["properties"]
    keys = list(props)
    head = ["| preset | " + " | ".join(keys) + " |", "| --- |" + " --- |" * len(keys)]
    rows = [
        f"| `{name}` | "
        + " | ".join(_literal(p.get(k, props[k].get("default", ""))) for k in keys)
        + " |"
        for name, p in presets.items()
    ]
    return ["The built-in presets (the default of `presets`):", "", *head, *rows, ""]


def markdown(schema: dict[str, Any] | None = None) -> str:
    """config/README.md for `schema` (default: the workflow's config schema)."""
    schema = cfg.load_schema() if schema is None else schema
    intro = [
        "# Configuration",
        "",
        "<!-- generated by `python -m tapcolumn.schema_doc > config/README.md` from",
        "workflow/schemas/config.schema.yaml; tests/test_columns.py checks it is current -->",
        "",
        "The study configs: `config.yaml` (top level, the default study of `make run`),",
        "`config/smoke.yaml` (the workflow tests) and `config/paper.yaml` (the paper's full study,",
        "for a cluster: docs/cluster.md). `tapcolumn check-config FILE` validates one against",
        "the schema, which is the single description of every key; this page lays it out.",
        "",
        _paragraph(schema.get("description", "")),
        "",
    ]
    body = _section("Top-level keys", schema, schema, "")
    presets = _presets_table(schema)
    # the built-in presets right after the preset keys they fill in
    at = body.index("## `presets.<name>`") if "## `presets.<name>`" in body else len(body)
    end = next((i for i in range(at + 1, len(body)) if body[i].startswith("## ")), len(body))
    body = body[:end] + presets + body[end:]
    return "\n".join(intro + body).rstrip("\n") + "\n"


if __name__ == "__main__":
    print(markdown(), end="")
