"""Neural A* (Yonetani et al., ICML 2021; the paper's reference [40]) without a deep-learning framework.

The paper's Fig. 3 compares Neural A* with the other path planners. This package is that planner:

- :mod:`~mrtpp.baselines.paths.neural_astar.planner`: the planner, the encoder's costs searched with the
  authors' rule on the grid planners' grids;
- :mod:`~mrtpp.baselines.paths.neural_astar.checkpoint`: reads a PyTorch checkpoint's tensors without
  running pickled code;
- :mod:`~mrtpp.baselines.paths.neural_astar.weights`: the project's ``.npz`` weights format (convert, load,
  check);
- :mod:`~mrtpp.baselines.paths.neural_astar.encoder`: the authors' CNN cost encoder in NumPy, whole map or
  any window;
- :mod:`~mrtpp.baselines.paths.neural_astar.train`: training the encoder on crops of our maps (needs the
  optional ``neural`` extra, PyTorch);
- ``data/``: the authors' converted weights, their licence and a NOTICE of provenance, and ours.

The ``mrtpp neural-astar`` commands are in :mod:`mrtpp.cli.neural_astar`.
"""
