"""The ``mrtpp`` application and its command groups; the commands are registered by the modules of
:mod:`mrtpp.cli` and by :mod:`mrtpp.cli.neural_astar`, in the order ``--help`` lists them. Every group is a
:class:`~mrtpp.cli.plain.PlainTyper`: ``-h`` and ``--help``, plain metavars."""

from __future__ import annotations

from mrtpp.cli.plain import PlainTyper

app = PlainTyper(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                 help="Multi-robot task and path planning benchmarks (OVS + memory-aware auction).")
maps_app = PlainTyper(no_args_is_help=True, help="Built-in maps: list, draw, generate.")
app.add_typer(maps_app, name="maps")
neural_astar_app = PlainTyper(no_args_is_help=True, help="Neural A* weights: convert a checkpoint, train.")
app.add_typer(neural_astar_app, name="neural-astar")
store_app = PlainTyper(no_args_is_help=True, help="The results store: convert one written by an earlier mrtpp.")
app.add_typer(store_app, name="store")
best_app = PlainTyper(no_args_is_help=True, help="Best-known solutions, one registry for every results folder: "
                      "improve them with long searches, say who found them.")
app.add_typer(best_app, name="best-known")
