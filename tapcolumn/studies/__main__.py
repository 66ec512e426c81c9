"""`python -m tapcolumn.studies`: the commands the studies' rules run (and a user may run)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from tapcolumn.errors import TapcolumnError
from tapcolumn.studies import cache, cell, spec, summarise


def _specs(args: argparse.Namespace) -> int:
    studies = spec.load(args.config)
    for name in args.study or list(studies):
        if name not in studies:
            raise spec.StudyError(f"{args.config}: no study {name!r} (known: {', '.join(studies)})")
        spec.write_specs(studies[name], args.root)
        for c in studies[name].cells:
            print(spec.cell_spec_path(name, c.setting, c.cell))
    return 0


def _run_cell(args: argparse.Namespace) -> int:
    cell.run_cell(spec.read_cell(args.spec), args.cache, args.out, args.failed)
    return 0


def _collect(args: argparse.Namespace) -> int:
    runs = cache.collect(args.cells)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    runs.to_csv(args.out, index=False)
    return 0


def _summarise(args: argparse.Namespace) -> int:
    record = json.loads(args.record.read_text())
    runs = cache.read_table(args.runs)
    args.out.mkdir(parents=True, exist_ok=True)
    if args.target == "cross_engine":
        walls = cache.read_table(args.walls_runs) if args.walls_runs else None
        summarise.cross_engine(runs, record, args.out, walls)
    elif args.target in ("hard_vs_soft", "own_time_step"):
        path = args.soft_runs or summarise.soft_runs_path()
        soft = cache.read_table(path) if path else None
        summarise.SUMMARIES[args.target](runs, record, args.out, soft, str(path or ""))
        print(f"{args.target}: soft runs from {path or 'nowhere (none found)'}", file=sys.stderr)
    else:
        summarise.SUMMARIES[args.target](runs, record, args.out)
    return 0


def _store(args: argparse.Namespace) -> int:
    try:
        for path in summarise.store(args.target, args.results, args.data):
            print(path)
    except (KeyError, FileNotFoundError) as exc:
        raise spec.StudyError(str(exc).strip("'\"")) from None
    return 0


def _import_legacy(args: argparse.Namespace) -> int:
    """Seed a study's cache with stored runs (data/studies/, either format), so it resumes
    from them instead of from nothing."""
    study = spec.load(args.config)[args.study]
    runs = cache.read_runs(args.runs, study.name)
    written = 0
    for c in study.cells:
        rows = runs[(runs.setting == c.setting) & (runs.cell == c.cell)]
        path = args.root / spec.study_dir(study.name) / "cache" / c.setting / f"{c.cell}.csv"
        if rows.empty:
            continue
        if path.exists():
            raise spec.StudyError(f"{path}: cache exists; import only into an empty study")
        for _, row in rows.sort_values("seed").iterrows():
            cache.append_row(path, {**row.to_dict(), "fingerprint": c.fingerprint()})
            written += 1
    print(f"{written} of {len(runs)} runs imported into {spec.study_dir(study.name)}/cache")
    return 0


def _seed_cache(args: argparse.Namespace) -> int:
    """Start each cell's cache that has none from the study's stored runs (data/studies/)."""
    study = spec.load(args.config)[args.study]
    if args.runs is None:
        if args.study not in summarise.STORED:
            raise spec.StudyError(f"study {args.study!r} stores no runs table: give --runs")
        args.runs = summarise.DATA_DIR / summarise.STORED[args.study]["runs.csv"]
    if not args.runs.is_file():
        print(f"{args.runs}: nothing stored yet; every pour runs", file=sys.stderr)
        return 0
    runs = cache.read_stored_runs(args.runs)
    written = other = 0
    for c in study.cells:
        path = args.root / spec.study_dir(study.name) / "cache" / c.setting / f"{c.cell}.csv"
        rows, skipped = cache.seed(path, c, runs)
        written, other = written + rows, other + skipped
    note = f" ({other} of other physics left out)" if other else ""
    print(f"{written} stored pours seeded into {spec.study_dir(study.name)}/cache{note}")
    return 0


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m tapcolumn.studies", description=__doc__)
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("specs", help="write the cell specs of studies (what the rules read)")
    p.add_argument("--config", type=Path, default=spec.DEFAULT_PATH)
    p.add_argument("--root", type=Path, default=Path("."), help="directory holding results/")
    p.add_argument("study", nargs="*")
    p.set_defaults(func=_specs)
    p = sub.add_parser("run-cell", help="run the missing pours of one (setting, cell)")
    p.add_argument("--spec", type=Path, required=True)
    p.add_argument("--cache", type=Path, required=True)
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--failed", type=Path, help="where failed pours' engine directories go")
    p.set_defaults(func=_run_cell)
    p = sub.add_parser("collect", help="one runs table from the cells' outputs")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("cells", type=Path, nargs="+")
    p.set_defaults(func=_collect)
    p = sub.add_parser("summarise", help="a study target's tables from its runs")
    p.add_argument("target", choices=sorted(summarise.SUMMARIES))
    p.add_argument("--record", type=Path, required=True, help="the study's study.json")
    p.add_argument("--runs", type=Path, required=True)
    p.add_argument("--walls-runs", type=Path, help="cross_engine: the ablation's runs")
    p.add_argument(
        "--soft-runs",
        type=Path,
        help="hard_vs_soft: paired_pours' runs table (default: results/studies/paired_pours/"
        "runs.csv if present, else data/studies/paired_pours_runs.csv)",
    )
    p.add_argument("--out", type=Path, required=True)
    p.set_defaults(func=_summarise)
    p = sub.add_parser("store", help="copy a finished study's tables to data/studies/")
    p.add_argument("target", choices=sorted(summarise.STORED))
    p.add_argument("--results", type=Path, default=Path(spec.STUDIES_DIR))
    p.add_argument("--data", type=Path, default=summarise.DATA_DIR)
    p.set_defaults(func=_store)
    p = sub.add_parser(
        "seed-cache", help="start the cells' caches that have none from the stored runs"
    )
    p.add_argument("study")
    p.add_argument("--runs", type=Path, help="default: the study's table in data/studies/")
    p.add_argument("--config", type=Path, default=spec.DEFAULT_PATH)
    p.add_argument("--root", type=Path, default=Path("."))
    p.set_defaults(func=_seed_cache)
    p = sub.add_parser("import-legacy", help="seed a study's cache with stored runs")
    p.add_argument("study")
    p.add_argument("runs", type=Path)
    p.add_argument("--config", type=Path, default=spec.DEFAULT_PATH)
    p.add_argument("--root", type=Path, default=Path("."))
    p.set_defaults(func=_import_legacy)
    return ap


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.func(args)
    except TapcolumnError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
