"""Where the data files shipped inside the package are found.

``mrtpp/scenarios/`` holds the benchmark grids (``*.toml``), the built-in maps (``maps/``) and the
paper's published figures (``paper/``). It is package data (``pyproject.toml``), so it is found next
to this module in an editable and in a regular install alike, whatever the working folder.
"""

from pathlib import Path

SCENARIO_DIR = Path(__file__).resolve().parents[1] / "scenarios"
