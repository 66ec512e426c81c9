"""The package structure: imports run one way, each physical quantity is defined once, every
subcommand says what it does. Reads the source; no engine."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

from analysis import geometry
from tapcolumn import config as cfg
from tapcolumn.commands import COMMANDS

REPO = Path(__file__).resolve().parent.parent
PACKAGES = ("tapcolumn", "analysis")


def module_name(path: Path) -> str:
    parts = path.relative_to(REPO).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def project_imports() -> dict[str, set[str]]:
    """Module -> the project modules it imports, at any depth (function-level imports too)."""
    modules = {module_name(p): p for pkg in PACKAGES for p in sorted((REPO / pkg).rglob("*.py"))}
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        targets: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                # `from pkg import mod` imports pkg.mod when that is a module
                names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            else:
                continue
            targets |= {n for n in names if n in modules and n != name}
        graph[name] = targets
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}  # 1 on the stack, 2 done
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt) :] + [nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)):
            return found
    return None


def test_the_import_walk_sees_the_package():
    graph = project_imports()
    assert "tapcolumn.segment" in graph and "analysis.bowles_ashwin" in graph
    assert "tapcolumn.observables" in graph["tapcolumn.segment"]
    assert "analysis.geometry" in graph["analysis.bowles_ashwin"]


def test_imports_have_no_cycle():
    cycle = find_cycle(project_imports())
    assert cycle is None, " -> ".join(cycle or [])


def test_cycle_finder_finds_a_planted_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_analysis_never_imports_tapcolumn():
    offenders = {
        (mod, dep)
        for mod, deps in project_imports().items()
        if mod.startswith("analysis")
        for dep in deps
        if dep.startswith("tapcolumn")
    }
    assert not offenders, sorted(offenders)


def test_channel_bound_is_defined_once():
    """The schema's H bound is the geometry's 1 + sqrt(3/4), to the last digit."""
    scene = cfg.load_schema()["$defs"]["scene"]["properties"]["H"]
    assert scene["exclusiveMaximum"] == geometry.H_MAX
    widths = cfg.load_schema()["properties"]["steady"]["properties"]["widths"]["items"]
    assert widths["exclusiveMaximum"] == geometry.H_MAX


def test_zigzag_gap_and_bound_live_only_in_analysis_geometry():
    definitions = []
    for pkg in PACKAGES:
        for path in (REPO / pkg).rglob("*.py"):
            tree = ast.parse(path.read_text())
            for node in ast.walk(tree):
                if isinstance(node, ast.FunctionDef) and node.name == "zigzag_gap":
                    definitions.append(module_name(path))
                if isinstance(node, ast.Assign | ast.AnnAssign):
                    targets = node.targets if isinstance(node, ast.Assign) else [node.target]
                    if any(isinstance(t, ast.Name) and t.id == "H_MAX" for t in targets):
                        definitions.append(module_name(path) + ".H_MAX")
    assert sorted(definitions) == ["analysis.geometry", "analysis.geometry.H_MAX"]


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_every_subcommand_help_says_what_it_does(name):
    proc = subprocess.run(
        [sys.executable, "-m", "tapcolumn", name, "--help"],
        capture_output=True,
        text=True,
        check=True,
    )
    doc = (COMMANDS[name][1].__doc__ or "").strip().splitlines()
    assert doc and len(doc[0].split()) >= 5, f"{name}: no one-line description"
    assert " ".join(doc[0].split()) in " ".join(proc.stdout.split()), proc.stdout


def test_workflow_declares_every_table_a_figure_writes():
    """workflow/rules/common.smk lists the extra files of each figure without importing the
    figure modules (matplotlib at every parse); they must be the modules' own OUTPUTS."""
    import importlib
    import re

    text = (REPO / "workflow" / "rules" / "common.smk").read_text()
    declared = ast.literal_eval(re.search(r"^FIGURE_TABLES = (\{.*\})$", text, re.M).group(1))
    for name in (
        "fig1_columns",
        "fig3_phi_gamma",
        "fig4_scaled",
        "fig5_histograms",
        "fig6_fluctuations",
        "flat_measure",
        "fig2_analytic",
    ):
        outputs = importlib.import_module(f"analysis.figures.{name}").OUTPUTS
        assert outputs[:2] == (".png", ".pdf"), name
        assert list(outputs[2:]) == declared.get(name, []), name


def test_snakemake_lint_finds_nothing_but_the_documented_venv_choice(tmp_path):
    """`snakemake --lint` of the whole workflow: the only lint left is 'Specify a conda
    environment or container' (a pinned venv instead, docs/simulation.md says why)."""
    proc = subprocess.run(
        [
            str(Path(sys.executable).parent / "snakemake"),
            "--lint",
            "--snakefile",
            str(REPO / "Snakefile"),
            "--directory",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    lints = {
        line.strip().rstrip(":")
        for line in (proc.stdout + proc.stderr).splitlines()
        if line.startswith("    * ")
    }
    assert lints == {"* Specify a conda environment or container for each rule."}, lints
    written = [p for p in tmp_path.rglob("*") if p.is_file() and ".snakemake" not in p.parts]
    assert not written, f"the lint wrote {written}"  # Snakemake's own log aside
