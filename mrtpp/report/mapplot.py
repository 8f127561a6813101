"""Drawing polygon maps: obstacles, collision polygons, task and depot areas (Fig. 2 and Fig. 4 style).

:func:`write_map_png` (``mrtpp maps show``) draws one map. :func:`write_maps_figure` (``mrtpp maps
figure``) draws the project's built-in maps, and above them the paper's three maps (Section V-A and V-B)
from the folder it is given, as ``results/maps.png``. The paper's maps are not shipped with mrtpp.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.axes import Axes
from matplotlib.patches import Polygon as PolygonPatch, Rectangle

from mrtpp.core.errors import InputError
from mrtpp.maps import (
    ROBOT_RADIUS_M,
    PolygonMap,
    builtin_map_names,
    covered_fraction,
    load_map,
)
from mrtpp.planning.collision import CollisionModel
from mrtpp.report.figures import new_figure, save_png

_OBSTACLE = "#4d4d4d"
_COLLISION = "#c9c9c9"
_TASK_AREA = "#1f4fd1"
_DEPOT_AREA = "#6b3a1e"


def plot_map(pmap: PolygonMap, ax: Axes, robot_radius_m: float = 2.5) -> None:
    """Draw a map on ``ax``: obstacles, their collision polygons, the task area and the depot area.

    The collision polygons are the obstacles offset by ``c = r + 2e``, ``e = min(r / 5, 1.2)``
    (Section IV-A), drawn in light grey under the obstacles. The task area is a blue box and the depot
    area a dark brown box, as in the paper's Fig. 4; the bounds are the axis limits.

    Parameters
    ----------
    pmap : the map.
    ax : matplotlib axes to draw on.
    robot_radius_m : robot radius ``r`` in metres for the collision polygons.
    """
    model = CollisionModel.from_map(pmap, robot_radius_m)
    for polygon in model.collision_polygons:
        ax.add_patch(PolygonPatch(polygon, closed=True, facecolor=_COLLISION, edgecolor="none", zorder=1))
    for polygon in pmap.obstacles:
        ax.add_patch(PolygonPatch(polygon, closed=True, facecolor=_OBSTACLE, edgecolor="none", zorder=2))
    xmin, ymin, xmax, ymax = pmap.bounds
    width = max(xmax - xmin, ymax - ymin)
    areas = [(pmap.task_area, _TASK_AREA)]
    if pmap.depot_area is not None:
        areas.append((pmap.depot_area, _DEPOT_AREA))
    for (x0, y0, x1, y1), colour in areas:
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, edgecolor=colour,
                               linewidth=1.5, linestyle="--", zorder=3))
    ax.set_xlim(xmin - 0.01 * width, xmax + 0.01 * width)
    ax.set_ylim(ymin - 0.01 * width, ymax + 0.01 * width)
    ax.add_patch(Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, fill=False, edgecolor="black",
                           linewidth=0.8, zorder=4))
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def write_map_png(map_spec: str, out_png: str | Path, robot_radius_m: float | None = None) -> Path:
    """``mrtpp maps show``: one map (built-in name or file) drawn by :func:`plot_map` to ``out_png`` (its
    folder made if needed).

    ``robot_radius_m`` sizes the collision polygons; ``None`` is the built-in map's own radius (2.5 m
    for a map file).
    """
    pmap = load_map(map_spec)
    radius_m = robot_radius_m if robot_radius_m is not None else ROBOT_RADIUS_M.get(map_spec, 2.5)
    fig = new_figure(figsize=(9, 6))
    ax = fig.subplots()
    plot_map(pmap, ax, robot_radius_m=radius_m)
    ax.set_title(_title(pmap.name, pmap))
    key = [PolygonPatch([[0, 0]], facecolor=_OBSTACLE, label="obstacle"),
           PolygonPatch([[0, 0]], facecolor=_COLLISION, label=f"collision polygon (robot radius {radius_m:g} m)"),
           Rectangle((0, 0), 0, 0, fill=False, edgecolor=_TASK_AREA, linestyle="--", label="task area")]
    if pmap.depot_area is not None:
        key.append(Rectangle((0, 0), 0, 0, fill=False, edgecolor=_DEPOT_AREA, linestyle="--", label="depot area"))
    ax.legend(handles=key, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=len(key), frameon=False)
    return save_png(fig, out_png, dpi=150, bbox_inches="tight")


def _title(label: str, pmap: PolygonMap) -> str:
    return f"{label}: {len(pmap.obstacles)} obstacles, {100 * covered_fraction(pmap):.1f}% covered"


def write_maps_figure(out_png: str | Path, paper_dir: str | Path | None = None) -> Path:
    """Draw the project's built-in maps, with the paper's three maps above them when ``paper_dir`` is given.

    Parameters
    ----------
    out_png : PNG file to write (``results/maps.png`` in the repository).
    paper_dir : folder with ``paper-{large,medium,small}-map.json`` (they are not
        distributed with mrtpp); ``None`` draws only the built-in maps.

    Returns
    -------
    The path written.

    Raises
    ------
    InputError
        When ``paper_dir`` is given but lacks one of the three map files.
    """
    names = builtin_map_names()
    rows: list[list[tuple[str, PolygonMap, float]]] = []
    if paper_dir is not None:
        files = [Path(paper_dir) / f"paper-{name}-map.json" for name in names]
        missing = [f for f in files if not f.is_file()]
        if missing:
            raise InputError(f"{missing[0]}: no such file (the paper's maps are not shipped with mrtpp; "
                             f"give the folder holding paper-{{large,medium,small}}-map.json)")
        rows.append([(f"paper {name}", load_map(f), ROBOT_RADIUS_M[name]) for name, f in zip(names, files)])
    rows.append([(f"mrtpp {name}", load_map(name), ROBOT_RADIUS_M[name]) for name in names])
    fig = new_figure(figsize=(6 * len(names), 4.6 * len(rows)))
    axes = fig.subplots(len(rows), len(names), squeeze=False)
    for row, ax_row in zip(rows, axes):
        for (label, pmap, radius), ax in zip(row, ax_row):
            plot_map(pmap, ax, robot_radius_m=radius)
            ax.set_title(f"{_title(label, pmap)}\n(robot radius {radius:g} m)", fontsize=10)
    fig.tight_layout()
    return save_png(fig, out_png, dpi=130)
