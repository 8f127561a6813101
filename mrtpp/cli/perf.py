"""``mrtpp perf``: time fixed workloads, beside another revision in the same run."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Optional

import typer

from mrtpp.cli.app import app
from mrtpp.cli.ui import console, out, print_table


@app.command()
def perf(
    quick: bool = typer.Option(False, "--quick", help="Fewer repetitions of the same workloads."),
    large: bool = typer.Option(False, "--large", help="Instead of the regular workloads: the auction, LRCA and the "
                               "exact matrices at T1000 to T5000 (minutes; alone or with --against)."),
    out_file: Path = typer.Option(Path("results/perf.json"), "--out", help="JSON file to write."),
    check_file: Optional[Path] = typer.Option(None, "--check", show_default="no check", help="Baseline file: time "
                                              "the working tree beside the revision it names; fail on regressions."),
    against: Optional[str] = typer.Option(None, "--against", show_default="no revision", help="Time the working "
                                          "tree beside this revision (commit, tag, HEAD~1); fail on regressions."),
    tolerance: float = typer.Option(0.30, "--tolerance", help="Allowed slowdown against the revision (0.30 = 30%)."),
    save_baseline_file: Optional[Path] = typer.Option(None, "--save-baseline", show_default="none written",
                                                      help="Write a baseline file naming HEAD and its quality figures "
                                                      "(the code must be committed)."),
    inflation: bool = typer.Option(False, "--inflation", help="Instead: time solves alone and beside a busy "
                                   "search (what a second --workers would do to every stored time)."),
) -> None:
    """Time fixed workloads (medians); with --check or --against, beside another revision in the same run."""
    from mrtpp.perf.check import load_baseline
    from mrtpp.perf.session import check_options, inflation_report, run_perf, save_current_baseline
    from mrtpp.perf.workers import WorkerError

    if inflation:
        with console.status("inflation") as status:
            lines = inflation_report(progress=lambda text: status.update(f"inflation: {text}"))
        for line in lines:
            out.print(line)
        return
    check_options(tolerance, save_baseline_file, check_file, against)
    begin = time.perf_counter()
    try:
        with console.status("perf") as status:
            def progress(text: str) -> None:
                status.update(f"perf: {text}")

            if save_baseline_file is not None:
                path, baseline = save_current_baseline(save_baseline_file, quick, progress)
                out.print(f"wrote {path}: revision {baseline.revision[:12]}, {len(baseline.quality)} quality figures")
                return
            baseline = load_baseline(check_file) if check_file else None
            finished = run_perf(quick, baseline=baseline, against=against, tolerance=tolerance, progress=progress,
                                large=large)
    except WorkerError as err:
        print(f"perf: {err}", file=sys.stderr)
        raise typer.Exit(1) from None
    finished.write(out_file)
    flags = (" --quick" if quick else "") + (" --large" if large else "")
    print_table(f"mrtpp perf{flags} ({time.perf_counter() - begin:.0f} s)", *finished.table())
    out.print(f"wrote {out_file}")
    for line in finished.notes:
        print(f"perf: {line}", file=sys.stderr)
    if finished.revision is not None:
        for line in finished.problems:
            print(f"perf regression: {line}", file=sys.stderr)
        if finished.problems:
            raise typer.Exit(1)
        out.print(finished.verdict(tolerance))
