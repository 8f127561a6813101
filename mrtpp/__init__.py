"""mrtpp: multi-robot task and path planning in large cluttered maps.

The paper's two contributions live in :mod:`mrtpp.planning.ovs` (Obstacle-Vertex Search, Section IV-A)
and :mod:`mrtpp.auction` (memory-aware auction, Section IV-B); the baselines are in :mod:`baselines`.
"""

__version__ = "0.1.0"
