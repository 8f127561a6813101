"""mrtpp: multi-robot task and path planning in large cluttered maps.

The paper's two contributions live in :mod:`mrtpp.methods.ovs` (Obstacle-Vertex Search, Section IV-A)
and :mod:`mrtpp.methods.auction` (memory-aware auction, Section IV-B); the baselines are in :mod:`mrtpp.baselines`.
"""


def __getattr__(name: str):
    """``mrtpp.__version__``: the installed package's version, whose one source is pyproject.toml."""
    if name == "__version__":
        from importlib import metadata

        try:
            return metadata.version("mrtpp")
        except metadata.PackageNotFoundError:  # a source tree on sys.path without an install
            return "0+unknown"
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
