"""``mrtpp maps``: list, draw and generate the maps."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from mrtpp.cli.app import maps_app
from mrtpp.cli.ui import out


@maps_app.command("list")
def maps_list() -> None:
    """List the built-in maps with their size and obstacle coverage."""
    from mrtpp.maps import builtin_map_names, covered_fraction, load_map

    for name in builtin_map_names():
        pmap = load_map(name)
        xmin, ymin, xmax, ymax = pmap.bounds
        out.print(f"{name:8s} {xmax - xmin:g} x {ymax - ymin:g} m, {len(pmap.obstacles)} obstacles, "
                  f"{100 * covered_fraction(pmap):.1f}% covered")


@maps_app.command("show")
def maps_show(
    map_spec: str = typer.Argument(..., metavar="NAME|FILE", help="Built-in name or path to a map file."),
    out_png: Optional[Path] = typer.Option(None, "--out", show_default="results/maps/NAME.png",
                                           help="PNG file to write (its folder made if needed)."),
    robot_radius_m: Optional[float] = typer.Option(None, "--robot-radius", show_default="the map's own",
                                                   help="Robot radius for the collision polygons (m)."),
) -> None:
    """Draw a map: obstacles, collision polygons, task and depot areas."""
    from mrtpp.report.mapplot import write_map_png

    if out_png is None:
        out_png = Path("results/maps") / f"{Path(map_spec).stem}.png"
    out.print(f"wrote {write_map_png(map_spec, out_png, robot_radius_m)}")


@maps_app.command("generate")
def maps_generate(
    kind: str = typer.Argument(..., metavar="NAME", help="large, medium or small."),
    seed: int = typer.Option(..., "--seed", help="Generator seed."),
    out_file: Path = typer.Option(..., "--out", help="Map file to write (mrtpp-map/1)."),
) -> None:
    """Generate a map of the given kind with the project's seeded generator."""
    from mrtpp.maps import covered_fraction, generate_map, save_map

    pmap = generate_map(kind, seed)
    save_map(pmap, out_file)
    out.print(f"wrote {out_file}: {len(pmap.obstacles)} obstacles, {100 * covered_fraction(pmap):.1f}% covered")


@maps_app.command("figure")
def maps_figure(
    out_png: Path = typer.Option(Path("results/maps.png"), "--out", help="PNG file to write."),
    paper_maps: Optional[Path] = typer.Option(
        None, "--paper-maps", metavar="DIR", show_default="the built-in maps alone", help="Folder holding the "
        "paper's paper-large-map.json, paper-medium-map.json and paper-small-map.json (not shipped with mrtpp), "
        "drawn above the built-in maps."),
) -> None:
    """Draw the built-in maps side by side, with the paper's three maps above them when --paper-maps is given."""
    from mrtpp.report.mapplot import write_maps_figure

    out.print(f"wrote {write_maps_figure(out_png, paper_maps)}")
