"""Neural A* (Yonetani, Taniai, Barekatain, Nishimura, Kanezaki, ICML 2021): the paper's Fig. 3 learned
planner (Section V-A, reference [40]).

A convolutional encoder turns the grid map, the start and the goal into a cost per cell; A* then
searches with those costs and, since the costs are below one while the heuristic counts whole cells,
is drawn towards the goal and expands fewer cells than plain A*.

Grid, start/goal rule, time limit and smoothing
    Those of :mod:`mrtpp.baselines.paths.grid`, as for ``astar`` and ``jps``: the same rasterised 8-connected
    grid (no corner cutting), the same attachment of start and goal, the shared shortcut smoothing
    against the shared collision polygons, the paper's 1499.99 ms rule. The clock of a query covers the
    encoder work of that query and the search (:attr:`NeuralAStarPlanner.last_encoder_ms` is its
    encoder share).

Encoder (:mod:`mrtpp.baselines.paths.neural_astar.encoder`)
    The authors' "CNN" of depth 4 with their published weights (``weights="authors"``, the checkpoint
    ``mazes_032_moore_c8`` converted to ``mrtpp/baselines/paths/neural_astar/data/``; licence beside it) or ours
    (``weights="mrtpp"``, trained by ``mrtpp neural-astar train`` on crops of our maps), or an archive
    path. Input channels: the free-cell map (1 free, 0 blocked) and one-hot start plus one-hot goal.
    It was trained on 32 x 32 mazes; being fully convolutional (five 3 x 3 convolutions, no pooling,
    no dense layer) it runs unchanged on grids of any size, each cost depending on the 11 x 11 cells
    around it. Two ways to apply it, with the same costs:

    - ``encoder="incremental"`` (default): the start and goal enter only channel 1, so a query's costs
      differ from those of the map alone only within 5 cells of its start and goal. The map's costs are
      encoded once when the planner is built (untimed, like the grid itself) and each query recomputes
      the two 11 x 11 windows exactly.
    - ``encoder="full"``: the whole grid is encoded for every query, inside the clock, as the authors'
      code does; in row bands, the clock read between bands.

    A query's encoder work runs on one BLAS thread, as every other planner runs on one core.

Search rule (the authors', with ``g_ratio = 0.5``)
    A priority-queue A* (the authors' recommendation for inference on large maps) over free cells,
    ordered by ``f = g_ratio * g + (1 - g_ratio) * h``: ``g`` adds the predicted cost of every cell
    entered (a diagonal step costs the same as a straight one), ``h`` is the Chebyshev distance to the
    goal in cells plus 0.001 times the Euclidean distance (their tie-break); ties in ``f`` go to the
    smaller ``h``. A queued cell's ``g`` is lowered when a cheaper way to it appears (as in their
    differentiable A*); an expanded cell is never reopened. The open list, the loop and the time limit
    are those of :mod:`mrtpp.baselines.paths.grid_search`; :func:`neural_astar_successors` takes the
    step weights as parameters: with every cost 1, diagonal step ``sqrt(2)`` and no tie-break the search
    is exactly our ``astar``.
"""

from __future__ import annotations

import math
import os
import time
from functools import cache
from typing import Sequence

import numpy as np
from threadpoolctl import ThreadpoolController

from mrtpp.baselines.paths.grid import DEFAULT_TIME_LIMIT_MS, GridPlanner
from mrtpp.baselines.paths.grid_search import (
    GridSearch,
    diagonal_cells,
    improves,
    next_node,
    open_neighbour,
    reach,
    search_kernel,
)
from mrtpp.core.errors import InputError
from mrtpp.baselines.paths.neural_astar.encoder import RECEPTIVE_RADIUS, CNNEncoder, EncoderTimeout
from mrtpp.baselines.paths.neural_astar.weights import OURS, PRETRAINED, builtin_weights

G_RATIO = 0.5
"""The authors' weight of ``g`` against ``h`` (0 would be best-first search)."""

TIE_BREAK = 0.001
"""The authors' weight of the Euclidean distance added to the Chebyshev heuristic."""

WEIGHTS = {"authors": PRETRAINED, "mrtpp": OURS}
"""Built-in weights by name: the authors' published model and ours."""

@cache
def _blas() -> ThreadpoolController:
    """The process's thread pools (BLAS among them), inspected once, at the first query: inspecting them
    reads the loaded libraries."""
    return ThreadpoolController()


@search_kernel
def step_heuristic(cell: int, goal: int, nx: int, diagonal_step: float, tie_break: float) -> float:
    """Distance in cells on an empty grid with straight steps 1 and diagonal ``diagonal_step``, plus
    ``tie_break`` times the Euclidean distance (Chebyshev + 0.001 Euclid for the authors' rule)."""
    dr = abs(cell // nx - goal // nx)
    dc = abs(cell % nx - goal % nx)
    h = diagonal_cells(dr, dc, diagonal_step)
    if tie_break != 0.0:
        h += tie_break * math.sqrt(float(dr * dr + dc * dc))
    return h


@search_kernel
def neural_astar_successors(cur, free, cost, nx, ny, g_ratio, diagonal_step, tie_break, state, g, parent, seen,
                            closed, heap, heap_f, heap_h, pos) -> int:
    """Reach each open neighbour of ``cur`` to which this is a cheaper way, keyed ``g_ratio * g +
    (1 - g_ratio) * h``; returns the cells examined (8).

    Entering cell ``n`` costs ``cost[n]`` straight and ``diagonal_step * cost[n]`` diagonally.
    """
    row = cur // nx
    col = cur % nx
    g_cur = g[cur]
    for k in range(8):
        nb = open_neighbour(row, col, k, free, nx, ny, closed, state[0])
        if nb < 0:
            continue
        g_new = g_cur + (diagonal_step * cost[nb] if k >= 4 else cost[nb])
        if improves(nb, g_new, state[0], seen, g):
            h = step_heuristic(nb, state[3], nx, diagonal_step, tie_break)
            reach(nb, cur, g_new, g_ratio * g_new + (1.0 - g_ratio) * h, h, state, g, parent, seen, heap, heap_f,
                  heap_h, pos)
    return 8


@search_kernel
def neural_astar_step(budget, free, cost, nx, ny, g_ratio, diagonal_step, tie_break, state, g, parent, seen,
                      closed, heap, heap_f, heap_h, pos) -> int:
    """Expand cells in the order of ``g_ratio * g + (1 - g_ratio) * h`` until ``budget`` neighbour cells
    were examined; RUNNING, FOUND or EXHAUSTED."""
    until = state[4] + budget
    while True:
        cur = next_node(until, state, closed, heap, heap_f, heap_h, pos)
        if cur < 0:
            return cur
        state[4] += neural_astar_successors(cur, free, cost, nx, ny, g_ratio, diagonal_step, tie_break, state, g,
                                            parent, seen, closed, heap, heap_f, heap_h, pos)


class NeuralAStarSearch(GridSearch):
    """Resumable cost-weighted A* over a flat free-cell array (see :class:`GridSearch`).

    Attributes
    ----------
    cost : (ny * nx,) float64 cost of entering each cell; set before :meth:`search`.
    g_ratio, diagonal_step, tie_break : the search rule (module docstring); the defaults are the authors'.
    """

    def __init__(self, free: np.ndarray, nx: int, ny: int, g_ratio: float = G_RATIO,
                 diagonal_step: float = 1.0, tie_break: float = TIE_BREAK) -> None:
        super().__init__(free, nx, ny)
        self.cost = np.ones(self.free.size)
        self.g_ratio = float(g_ratio)
        self.diagonal_step = float(diagonal_step)
        self.tie_break = float(tie_break)

    def _step(self, budget: int) -> int:
        return int(neural_astar_step(budget, self.free, self.cost, self.nx, self.ny, self.g_ratio,
                                     self.diagonal_step, self.tie_break, *self.arrays))


def resolve_weights(weights: str | os.PathLike) -> str:
    """Path of the weights archive named ``weights``: ``authors``, ``mrtpp`` or a file."""
    if str(weights) in WEIGHTS:
        return str(builtin_weights(WEIGHTS[str(weights)]))
    if not os.path.isfile(weights):
        raise InputError(f"neural-astar weights '{weights}': not a file nor one of {', '.join(WEIGHTS)}")
    return str(weights)


class NeuralAStarPlanner(GridPlanner):
    """Neural A* on the grid of the collision polygons, then the shared smoothing (registry ``neural-astar``).

    Parameters
    ----------
    pmap, robot_radius_m, resolution_m, time_limit_ms : those of :class:`~mrtpp.baselines.paths.grid.GridPlanner`.
    weights : ``"authors"`` (the published model), ``"mrtpp"`` (ours) or a weights archive path.
    encoder : ``"incremental"`` or ``"full"`` (module docstring); the costs are the same.
    g_ratio : weight of ``g`` in the search order (the authors' 0.5).

    Attributes
    ----------
    last_encoder_ms : time the last query spent in the encoder (NaN when it did not reach it).
    last_expansions : cells the last query's search expanded (None when no search ran).
    """

    name = "neural-astar"
    search_class = NeuralAStarSearch

    def __init__(
        self, pmap, robot_radius_m: float = 2.5, resolution_m: float | None = None,
        time_limit_ms: float = DEFAULT_TIME_LIMIT_MS, weights: str = "authors", encoder: str = "incremental",
        g_ratio: float = G_RATIO,
    ) -> None:
        if encoder not in ("incremental", "full"):
            raise InputError(f"neural-astar encoder '{encoder}': expected 'incremental' or 'full'")
        if not 0.0 <= g_ratio <= 1.0:
            raise InputError(f"neural-astar g_ratio {g_ratio}: expected a number in [0, 1]")
        path = resolve_weights(weights)
        super().__init__(pmap, robot_radius_m, resolution_m, time_limit_ms)
        self.searcher.g_ratio = float(g_ratio)
        self.encoder = CNNEncoder(path)
        self.mode = encoder
        self.free2d = self.grid.free.reshape(self.grid.ny, self.grid.nx)
        self._inputs = CNNEncoder.inputs(self.free2d, None, None)
        self._map_costs = None
        if encoder == "incremental":
            self._map_costs = self.encoder.encode(self._inputs).astype(np.float64).reshape(-1)
            self.searcher.cost[:] = self._map_costs
        self.last_encoder_ms = math.nan
        self.params.update({"weights": str(weights), "encoder": encoder, "g_ratio": float(g_ratio)})

    def _window(self, cell: int) -> tuple[tuple[int, int], tuple[int, int]]:
        row, col = divmod(int(cell), self.grid.nx)
        return ((max(row - RECEPTIVE_RADIUS, 0), min(row + RECEPTIVE_RADIUS + 1, self.grid.ny)),
                (max(col - RECEPTIVE_RADIUS, 0), min(col + RECEPTIVE_RADIUS + 1, self.grid.nx)))

    def _encode_query(self, s: int, g: int, deadline_s: float) -> bool:
        """Put the costs of query ``(s, g)`` into the searcher; False when the deadline passed first."""
        x = self._inputs
        nx = self.grid.nx
        cells = [divmod(int(s), nx), divmod(int(g), nx)]
        for row, col in cells:
            x[row, col, 1] += 1.0
        try:
            if self.mode == "full":
                try:
                    self.searcher.cost[:] = self.encoder.encode(x, deadline_s).reshape(-1)
                except EncoderTimeout:
                    return False
                return True
            cost2d = self.searcher.cost.reshape(self.grid.ny, nx)
            for cell in (s, g):
                rows, cols = self._window(cell)
                cost2d[rows[0]:rows[1], cols[0]:cols[1]] = self.encoder.encode_region(x, rows, cols)
            return True
        finally:
            for row, col in cells:
                x[row, col, 1] = 0.0

    def _restore_map_costs(self, s: int, g: int) -> None:
        nx = self.grid.nx
        cost2d = self.searcher.cost.reshape(self.grid.ny, nx)
        base2d = self._map_costs.reshape(self.grid.ny, nx)
        for cell in (s, g):
            rows, cols = self._window(cell)
            cost2d[rows[0]:rows[1], cols[0]:cols[1]] = base2d[rows[0]:rows[1], cols[0]:cols[1]]

    def cell_path(self, start: Sequence[float], goal: Sequence[float], deadline_s: float = math.inf):
        """The raw search result for a world query: ``(cells, cost)``, None, or ``"timeout"``.

        ``cells`` are flat indices from the start's cell to the goal's; ``cost`` is the search's ``g``
        at the goal (sum of the predicted costs entered), not a length.
        """
        self.last_encoder_ms = math.nan
        return super().cell_path(start, goal, deadline_s)

    def _search(self, s: int, g: int, deadline_s: float):
        """Encode the query's costs (timed), then search between the attached cells ``s`` and ``g``."""
        begin = time.perf_counter()
        with _blas().limit(limits=1, user_api="blas"):
            encoded = self._encode_query(s, g, deadline_s)
        self.last_encoder_ms = 1000.0 * (time.perf_counter() - begin)
        try:
            if not encoded or time.perf_counter() > deadline_s:
                return "timeout"
            return super()._search(s, g, deadline_s)
        finally:
            if self.mode == "incremental":
                self._restore_map_costs(s, g)

    def cost_map(self, start_cell: int | None = None, goal_cell: int | None = None) -> np.ndarray:
        """(ny, nx) predicted costs of a query (of the map alone when both cells are None), untimed."""
        x = CNNEncoder.inputs(self.free2d, None if start_cell is None else divmod(int(start_cell), self.grid.nx),
                              None if goal_cell is None else divmod(int(goal_cell), self.grid.nx))
        return self.encoder.encode(x)
