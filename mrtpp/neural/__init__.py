"""Neural A* (Yonetani et al., ICML 2021; the paper's reference [40]) without a deep-learning framework.

The paper's Fig. 3 compares Neural A* with the other path planners. This package holds what the
planner (:mod:`baselines.paths.neural_astar`) needs besides the grid search:

- :mod:`mrtpp.neural.checkpoint`: reads a PyTorch checkpoint's tensors without running pickled code;
- :mod:`mrtpp.neural.weights`: the project's ``.npz`` weights format (convert, load, check);
- :mod:`mrtpp.neural.encoder`: the authors' CNN cost encoder in NumPy, whole map or any window;
- ``data/``: the authors' converted weights, their licence and a NOTICE of provenance, and ours.

Training on crops of our maps (needs the optional ``neural`` extra, PyTorch) needs the planner's grids and
searches, so it lives beside the planner (:mod:`baselines.paths.neural_astar_train`): this package never
imports a baseline. ``cli.py`` holds the ``mrtpp neural-astar`` commands (the command-line layer).
"""
