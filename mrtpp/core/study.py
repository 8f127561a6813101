"""Studies: every experiment is a study of one kind, declared in a scenario file.

A scenario file (``mrtpp/scenarios/*.toml`` or a file of your own) names its ``kind``: ``grid`` (the
default when the key is absent: Table I, smoke, a file of your own), ``scaling``, ``anytime`` or
``paths``. :data:`mrtpp.core.registry.STUDY_KINDS` maps each kind to the class that runs it, by string
(``module:Class``) and imported only when used; a new kind is one module and one line there (or, without
editing the package, ``MRTPP_STUDIES="kind=module:Class"`` or an entry point of group ``mrtpp.studies``).

A study class satisfies :class:`Study`: it is built from the scenario's path and parsed TOML, it lists
its cells (:meth:`Study.cells`, the one enumeration of what the study runs, each a typed key) and it
reproduces itself (:meth:`Study.reproduce`) with the command line's :class:`ReproduceOptions`, talking
to the user only through a :class:`StudyUi`, and returns the exit code. It declares the options it
takes (:attr:`Study.options`); :func:`reproduce_study` refuses any other that was given, naming it.
Every study stores its records in the results folder's ``runs.sqlite`` (grids their runs, the others
:mod:`mrtpp.store.records`), and :meth:`Study.report` rebuilds its tables from that store alone
(``mrtpp report``). A study that keeps records declares their keys (:attr:`Study.record_keys`).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, ContextManager, Iterable, Mapping, Protocol

from mrtpp.core import registry
from mrtpp.core.data import SCENARIO_DIR
from mrtpp.core.errors import InputError, shown

DEFAULT_KIND = "grid"


OPTION_FLAGS: dict[str, str] = {
    "trials": "--trials", "time_limit_s": "--time-limit", "budget_s": "--budget", "solvers": "--solvers",
    "workers": "--workers", "matrix_workers": "--matrix-workers", "scheduler": "--scheduler",
    "queries": "--queries", "maps": "--map", "retry_failed": "--retry-failed", "retry_shared": "--retry-shared",
    "best_known_file": "--best-known",
}
"""The options a study may take (:attr:`Study.options`), each :class:`ReproduceOptions` field with its
command-line flag; ``results_dir`` and ``command`` apply to every study."""


@dataclass(frozen=True)
class ReproduceOptions:
    """The options of ``mrtpp reproduce``; each study reads those it takes (``None``: the scenario's)."""

    results_dir: Path | None = None
    """The results folder (``None``: ``results/<study name>``, e.g. ``results/table1``)."""
    trials: int | None = None
    time_limit_s: float | None = None
    budget_s: float | None = None
    solvers: tuple[str, ...] = ()
    """Labels or registry names of the scenario's solvers to run (``()``: all of them)."""
    workers: int | None = None
    """Solves at a time (``None``: one)."""
    matrix_workers: int | None = None
    """Processes building cost matrices (``None``: every core)."""
    scheduler: str | None = None
    queries: int | None = None
    """Start/goal pairs per map of a path study."""
    maps: tuple[str, ...] = ()
    """``ENV=FILE`` map replacements of a path study."""
    retry_failed: bool = False
    retry_shared: bool = False
    best_known_file: Path | None = None
    command: str | None = None
    """The command line that ran the study, recorded in its report (``None``: ``mrtpp reproduce NAME``)."""

    def folder(self, study: str) -> Path:
        """The results folder of study ``study``: ``results_dir``, else ``results/<study>``."""
        return Path(self.results_dir) if self.results_dir is not None else Path("results") / study

    def given(self) -> list[str]:
        """The fields of :data:`OPTION_FLAGS` that differ from their defaults: the options that were given."""
        defaults = ReproduceOptions()
        return [name for name in OPTION_FLAGS if getattr(self, name) != getattr(defaults, name)]


class StudyUi(Protocol):
    """What a study may show: notes on stderr, lines and tables on stdout, and progress bars."""

    def note(self, text: str) -> None: ...

    def say(self, text: str) -> None: ...

    def table(self, title: str, columns: Iterable[str], rows: Iterable[Iterable[str]], no_wrap: bool = False) -> None: ...

    def progress(self) -> ContextManager[Any]: ...


class Study(Protocol):
    """One experiment: built from its scenario file, its cells enumerated once, reproduced on request."""

    kind: str
    options: frozenset[str]
    """The :class:`ReproduceOptions` fields it reads (keys of :data:`OPTION_FLAGS`); giving another is an error."""
    record_keys: Mapping[str, tuple[str, ...]]
    """For each ``kind`` of record it stores (:mod:`mrtpp.store.records`), the fields that identify one; a
    record of the same key replaces the stored one. A study that stores no records (a grid, whose runs have
    their own key) may leave it out."""
    path: Path

    def __init__(self, path: Path, data: dict) -> None: ...

    def cells(self) -> Iterable[Any]:
        """Every cell the study runs, in order, as typed keys (what one record is stored under)."""
        ...

    def reproduce(self, options: ReproduceOptions, ui: StudyUi) -> int:
        """Run every cell that is not stored yet, rebuild the report; the command's exit code."""
        ...

    def report(self, store: Any, results_dir: Path, ui: StudyUi) -> list[Path]:
        """Rebuild the study's tables and plots in ``results_dir`` from the open store; the files written."""
        ...


def scenario_reference(path: Path) -> str:
    """How a store names a study's scenario: the bare name of a built-in one, else the file's path."""
    path = Path(path).resolve()
    return path.stem if path.parent == SCENARIO_DIR else str(path)


def read_scenario(path: str | Path) -> tuple[Path, dict]:
    """The path and parsed TOML of a scenario file; a bare name such as ``table1`` means
    ``mrtpp/scenarios/table1.toml``. An unreadable or malformed file is an :class:`InputError`."""
    path = Path(path)
    if not path.suffix and not path.is_file():
        path = SCENARIO_DIR / f"{path}.toml"
    try:
        return path, tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as err:
        raise InputError(f"{path}: cannot read scenario ({err})") from None


def scenario_kind(path: Path, data: dict) -> str:
    """The ``kind`` a scenario declares (``grid`` when it declares none); an unknown kind is an InputError."""
    kind = data.get("kind", DEFAULT_KIND)
    kinds = registry.studies.names()
    if not isinstance(kind, str) or kind not in kinds:
        raise InputError(f"{path}: unknown study kind {shown(kind)} (known: {', '.join(sorted(kinds))})")
    return kind


def record_keys(study: Study) -> Mapping[str, tuple[str, ...]]:
    """The record keys ``study`` declares (:attr:`Study.record_keys`); none when it leaves them out."""
    return getattr(study, "record_keys", {})


def check_kind(path: Path, data: dict, *expected: str) -> None:
    """An InputError unless the scenario's ``kind`` (when it has one) is one of ``expected``; loaders call it."""
    kind = data.get("kind", expected[0])
    if kind not in expected:
        raise InputError(f"{path}: a scenario of kind {shown(kind)}, not a {' or '.join(expected)} study")


def study_class(kind: str) -> Callable[[Path, dict], Study]:
    """The class that runs studies of ``kind`` (imported now)."""
    return registry.studies.load(kind)


def load_study(what: str | Path) -> Study:
    """The study a scenario file declares; a bare name such as ``table1`` is ``mrtpp/scenarios/table1.toml``."""
    path, data = read_scenario(what)
    return study_class(scenario_kind(path, data))(path, data)


def kind_phrase(kind: str) -> str:
    """How an error names a study's kind: ``a grid``, ``a paths study``, ``an anytime study``."""
    if kind == "grid":
        return "a grid"
    return f"{'an' if kind[:1] in 'aeiou' else 'a'} {kind} study"


def check_options(study: Study, options: ReproduceOptions) -> None:
    """An InputError naming the first option given that ``study`` does not take (:attr:`Study.options`;
    a plug-in study that declares none takes them all)."""
    taken = getattr(study, "options", None)
    if taken is None:
        return
    for name in options.given():
        if name not in taken:
            raise InputError(f"{OPTION_FLAGS[name]} does not apply to study '{Path(study.path).stem}' "
                             f"({kind_phrase(study.kind)})")


def check_solvers(wanted: Iterable[str], known: Iterable[str], study: str) -> None:
    """An InputError unless every name of ``--solvers`` is one of ``known`` (the study's labels and
    names), listing them."""
    known = list(dict.fromkeys(known))
    unknown = [name for name in wanted if name not in known]
    if unknown:
        raise InputError(f"--solvers: no solver '{unknown[0]}' in study '{study}' (its solvers: {', '.join(known)})")


def reproduce_study(what: str | Path, options: ReproduceOptions, ui: StudyUi) -> int:
    """``mrtpp reproduce``: the study ``what`` names (:func:`load_study`), its options checked
    (:func:`check_options`), reproduced; the exit code."""
    study = load_study(what)
    check_options(study, options)
    return study.reproduce(options, ui)
