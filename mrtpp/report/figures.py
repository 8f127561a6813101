"""The figures every picture of mrtpp is drawn on: a :class:`matplotlib.figure.Figure` on its own Agg canvas.

No picture goes through :mod:`matplotlib.pyplot`, so drawing one chooses no backend and leaves
matplotlib's global state as it was: a program that imports mrtpp keeps its own backend, and importing a
report module draws nothing and sets nothing.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure


def new_figure(**options) -> Figure:
    """A figure with its Agg canvas attached; ``options`` are :class:`~matplotlib.figure.Figure`'s
    (``figsize`` in inches, ``layout``)."""
    figure = Figure(**options)
    FigureCanvasAgg(figure)
    return figure


def save_png(figure: Figure, out_png: str | Path, dpi: int, **options) -> Path:
    """Write ``figure`` to ``out_png`` at ``dpi`` dots per inch (its folder made if needed); ``options``
    are :meth:`~matplotlib.figure.Figure.savefig`'s (``bbox_inches``). Returns the path."""
    out_png = Path(out_png)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out_png, dpi=dpi, **options)
    return out_png
