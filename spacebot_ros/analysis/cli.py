"""``spacebot analyze BAG [BAG ...]``: the paper's Tables 3-6 and Figs. 6-9 from recorded runs.

Bags from the node graph and from the in-process simulator read the same way. A bag that cannot
be analysed is reported by name with what is wrong with it (exit status 2), never with a
traceback; ``--debug`` re-raises for developers.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from spacebot_ros.analysis.bagread import AnalysisError, RunData, read_run, section
from spacebot_ros.analysis.paper_values import SCHEMES, WINDOW_S, scheme_key
from spacebot_ros.analysis.tables import (
    build_tables,
    describe_run,
    document_markdown,
    summary_json,
    tables_csv,
    tables_markdown,
)

PROG = "spacebot analyze"
EXIT_BAD_INPUT = 2


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Offline analysis of recorded runs (rosbag2/MCAP, read through rosbags): "
        "prints the paper's Tables 3-6 for the bags side by side, writes them as "
        "Markdown, CSV and JSON, and draws Figs. 6-9 (plus attitude and torques) "
        "as PNG.",
    )
    p.add_argument(
        "bags",
        nargs="*",
        metavar="BAG",
        help="run directory (metadata.yaml + .mcap), its .mcap, or a directory of run directories",
    )
    p.add_argument(
        "--window",
        nargs=2,
        type=float,
        metavar=("LO", "HI"),
        default=None,
        help="metrics window in seconds for every run (default: each run's own "
        "run.metrics_window from its metadata, e.g. 10-40 s for a capture run; the "
        f"paper's {WINDOW_S[0]:g}-{WINDOW_S[1]:g} s for a bag that names none)",
    )
    p.add_argument(
        "--label",
        action="append",
        default=[],
        metavar="NAME",
        help="name of the i-th run in tables and legends (repeat, in bag order); "
        "default: run.name and planner/controller choices from the bag",
    )
    p.add_argument(
        "--paper",
        nargs="*",
        metavar="SCHEME",
        default=None,
        help="add the paper's values as columns: s1_rbf, s2_elm, s3_robust_elm, "
        "s4_pso_elm (controller.scheme, or a config/schemes preset name), or S1..S4; "
        "with no SCHEME, those of the runs' controllers (all four if none matches)",
    )
    p.add_argument(
        "--out",
        metavar="DIR",
        help="output directory (default: next to the bags, <bag>-analysis for one "
        "bag, analysis-<hash> in their common parent for several)",
    )
    p.add_argument("--no-figures", action="store_true", help="tables only")
    p.add_argument(
        "--max-points",
        type=int,
        default=20_000,
        metavar="N",
        help="points kept per plotted series (decimated; 0 keeps every sample)",
    )
    p.add_argument("--dpi", type=int, default=120, help="PNG resolution")
    p.add_argument(
        "--show-config",
        action="store_true",
        help="also print each run's parameter files as stored in the bag",
    )
    p.add_argument(
        "--keep-going",
        action="store_true",
        help="analyse the good bags when some are bad (still exits 2)",
    )
    p.add_argument("--debug", action="store_true", help="show tracebacks")
    return p


def _is_run(d: Path) -> bool:
    return (d / "metadata.yaml").is_file() or any(d.glob("*.mcap"))


def expand_bags(paths: Sequence[str], found: list[str] | None = None) -> list[Path]:
    """Each argument as given, except a directory that is not a run becomes the runs under it.

    The search recurses (``bags/`` finds ``bags/plan-compare/*`` too) and does not look inside
    a run directory; ``found`` receives one line per searched directory saying what it held.
    """
    out: list[Path] = []
    for text in paths:
        p = Path(text)
        if p.is_dir() and not _is_run(p):
            runs = []
            for root, dirs, _files in os.walk(p):
                dirs.sort()
                here = Path(root)
                if here != p and _is_run(here):
                    runs.append(here)
                    dirs[:] = []  # a run's own subdirectories are not runs
            if runs:
                out.extend(runs)
                if found is not None:
                    by_dir: dict[Path, int] = {}
                    for r in runs:
                        by_dir[r.parent] = by_dir.get(r.parent, 0) + 1
                    found.append(
                        f"{p}: {len(runs)} run(s) found ("
                        + ", ".join(f"{n} in {d}/" for d, n in by_dir.items())
                        + ")"
                    )
                continue
        out.append(p)
    return out


def default_out_dir(bags: Sequence[Path]) -> Path:
    """Next to the bags: ``<bag>-analysis`` for one, ``analysis-<hash>`` for a set."""
    resolved = [b.resolve() for b in bags]
    if len(resolved) == 1:
        return resolved[0].parent / f"{resolved[0].name}-analysis"
    parent = Path(os.path.commonpath([str(b.parent) for b in resolved]))
    digest = hashlib.sha1("\n".join(map(str, resolved)).encode()).hexdigest()[:8]
    return parent / f"analysis-{digest}"


def unique_labels(runs: Sequence[RunData]) -> None:
    """Make labels distinct: add the run's kind (sim/graph), then its directory name."""

    def clashes() -> set[str]:
        seen: dict[str, int] = {}
        for r in runs:
            seen[r.label] = seen.get(r.label, 0) + 1
        return {k for k, v in seen.items() if v > 1}

    dup = clashes()
    for r in runs:
        if r.label in dup and r.info and r.info.get("kind"):
            r.label = f"{r.label} [{r.info['kind']}]"
    dup = clashes()
    for r in runs:
        if r.label in dup:
            r.label = f"{r.label} <{r.path.name}>"


def paper_columns(choice: list[str] | None, runs: Sequence[RunData]) -> list[str]:
    """Which paper schemes get a column (see --paper)."""
    if choice is None:
        return []
    if choice:
        keys = []
        for name in choice:
            key = scheme_key(name)
            if key is None:
                raise ValueError(
                    f"--paper {name!r}: not a scheme of the paper; allowed: S1..S4, "
                    + ", ".join(s.controller for s in SCHEMES.values())
                    + " (or a preset name such as s4_pso_elm_1khz)"
                )
            keys.append(key)
        return list(dict.fromkeys(keys))
    keys = [k for r in runs if (k := scheme_key(section(r.info, "controller").get("scheme")))]
    return sorted(set(keys)) or list(SCHEMES)


def _quiet_stdout() -> None:
    """The reader of our stdout went away (``| head``): drop further output, keep working."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # stdout is not a file (captured): nothing to redirect
        pass
    finally:
        os.close(devnull)


def say(text: str = "") -> None:
    """print() that survives a closed pipe: the output files are still written."""
    try:
        print(text, flush=True)
    except BrokenPipeError:
        _quiet_stdout()


def main(argv: Sequence[str] | None = None) -> int:
    """Analyse the bags named in ``argv``; 0 on success, 2 when any input is bad."""
    parser = build_parser()
    args = parser.parse_args(argv)
    err = sys.stderr
    if args.paper:  # `--paper s4_pso_elm BAG`: the bag is not a scheme name
        bags_given = [p for p in args.paper if scheme_key(p) is None and Path(p).exists()]
        args.paper = [p for p in args.paper if p not in bags_given]
        args.bags = bags_given + list(args.bags)
    if not args.bags:
        parser.print_usage(err)
        print(f"{PROG}: error: no BAG given", file=err)
        return EXIT_BAD_INPUT
    window = tuple(args.window) if args.window is not None else None
    if window is not None and not window[0] < window[1]:
        print(f"{PROG}: --window {window[0]:g} {window[1]:g}: LO must be below HI", file=err)
        return EXIT_BAD_INPUT
    found: list[str] = []
    bags = expand_bags(args.bags, found)
    if len(args.label) > len(bags):
        print(f"{PROG}: {len(args.label)} --label given for {len(bags)} bags", file=err)
        return EXIT_BAD_INPUT
    max_points = args.max_points if args.max_points > 0 else None

    runs: list[RunData] = []
    failures: list[str] = []
    for i, bag in enumerate(bags):
        label = args.label[i] if i < len(args.label) else None
        try:
            runs.append(read_run(bag, window, max_points, label))
        except AnalysisError as exc:
            if args.debug:
                raise
            failures.append(f"{PROG}: error: {exc.path}: {exc.what}")
    for line in failures:
        print(line, file=err)
    if failures and (not args.keep_going or not runs):
        return EXIT_BAD_INPUT
    unique_labels(runs)
    try:
        paper = paper_columns(args.paper, runs)
    except ValueError as exc:
        print(f"{PROG}: {exc}", file=err)
        return EXIT_BAD_INPUT

    for line in found:
        say(line)
    windows = {r.window_text() for r in runs}
    say(
        f"runs ({len(runs)}), metrics window "
        + (next(iter(windows)) if len(windows) == 1 else "per run (see each run's window)")
        + (" (--window)" if window is not None else "")
        + ":"
    )
    for i, run in enumerate(runs, 1):
        say("\n".join(describe_run(i, run)))
        for note in run.notes:
            say(f"    note      : {note}")
        if args.show_config:
            for name, text in ((run.info or {}).get("parameter_files") or {}).items():
                say(f"    --- {name} ---")
                say("\n".join(f"    {line}" for line in str(text).splitlines()))
    tables = build_tables(runs, paper)
    say()
    say(tables_markdown(tables))

    out = Path(args.out) if args.out else default_out_dir([r.path for r in runs])
    try:
        out.mkdir(parents=True, exist_ok=True)
        figures: dict[str, str] = {}
        fig_notes: list[str] = []
        if not args.no_figures:
            from spacebot_ros.analysis.figures import write_figures  # matplotlib: only if used

            paths, fig_notes = write_figures(runs, out, dpi=args.dpi)
            figures = {name: p.name for name, p in paths.items()}
            from spacebot_ros.analysis.payload_figure import NAME, write_payload_figure

            est_path, est_notes = write_payload_figure(runs, out, dpi=args.dpi)
            fig_notes += est_notes
            if est_path is not None:
                figures[NAME] = est_path.name
        (out / "tables.md").write_text(document_markdown(runs, tables, figures, fig_notes))
        (out / "tables.csv").write_text(tables_csv(tables))
        (out / "summary.json").write_text(summary_json(runs, tables, figures, fig_notes))
    except OSError as exc:
        if args.debug:
            raise
        print(
            f"{PROG}: error: cannot write to {out}: {exc.strerror or exc}; use --out DIR", file=err
        )
        return EXIT_BAD_INPUT
    for note in fig_notes:
        say(f"note: {note}")
    say(
        f"wrote {out}/: tables.md, tables.csv, summary.json"
        + (", " + ", ".join(f"{n}.png" for n in figures) if figures else "")
    )
    return EXIT_BAD_INPUT if failures else 0


if __name__ == "__main__":
    sys.exit(main())
