"""The report of the Fig. 3 path experiment: ``paths.csv``, ``paths.md``, ``paths.png`` and the paper comparison.

The experiment (:func:`mrtpp.experiments.paths.run_paths_experiment`) runs the queries and returns their
summary table; this module writes it out, as :mod:`mrtpp.report.build` does for a benchmark grid.
"""

from __future__ import annotations

import os
from importlib import metadata
from pathlib import Path

import pandas as pd

from mrtpp.experiments.paths import PathsConfig, paths_markdown, plot_paths
from mrtpp.core.provenance import machine, versions
from mrtpp.report.vs_paper import write_paths_vs_paper


def report_footer(config: PathsConfig, tests: int, results_dir: str | os.PathLike) -> list[str]:
    """Markdown lines: the command that reproduces the run, the machine (with its load) and the versions."""
    maps = " ".join(f"--map {entry.env}={entry.map}" for entry in config.maps)
    host = machine()
    load = os.getloadavg()
    found = versions()
    for name in ("torch", "threadpoolctl"):
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return ["", f"Command: `mrtpp reproduce paths --queries {tests} {maps} --results {results_dir}`.", "",
            f"Machine: {host['processor']}, {host['cpus']} cores ({host['system']} {host['machine']}); load "
            f"average when this report was written (1, 5, 15 min): {load[0]:.1f}, {load[1]:.1f}, {load[2]:.1f} "
            "(a load above the core count means the timed queries shared the cores with other work).", "",
            "Versions: " + ", ".join(f"{k} {v}" for k, v in sorted(found.items())) + ".", ""]


def write_paths_report(table: pd.DataFrame, results_dir: str | os.PathLike,
                       config: PathsConfig | None = None) -> list[Path]:
    """Write ``paths.csv``, ``paths.md`` and ``paths.png`` into ``results_dir``; return their paths.

    With ``config``, ``paths.md`` ends with the reproducing command, the machine and the versions.
    ``paths-vs-paper.csv`` and ``.md`` set the table beside the paper's Fig. 3 and check its claims
    (:mod:`mrtpp.report.vs_paper`).
    """
    results_dir = Path(results_dir)
    results_dir.mkdir(parents=True, exist_ok=True)
    csv_path = results_dir / "paths.csv"
    md_path = results_dir / "paths.md"
    table.to_csv(csv_path, index=False, float_format="%.4f")
    footer = None
    if config is not None:
        footer = report_footer(config, int(table["tests"].max()), results_dir)
    md_path.write_text(paths_markdown(table, footer))
    maps = {entry.env: entry.map for entry in config.maps} if config is not None else None
    return [csv_path, md_path, plot_paths(table, results_dir / "paths.png"),
            *write_paths_vs_paper(table, results_dir, maps)]
