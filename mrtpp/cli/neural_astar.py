"""``mrtpp neural-astar``: convert the authors' checkpoint to our weights archive, train our own."""

from __future__ import annotations

from pathlib import Path

import typer

from mrtpp.cli.app import neural_astar_app


@neural_astar_app.command("convert")
def convert(
    checkpoint: Path = typer.Argument(..., metavar="FILE", help="PyTorch (Lightning) checkpoint of the "
                                      "authors' CNN encoder, e.g. mazes_032_moore_c8.ckpt."),
    out_file: Path = typer.Option(..., "--out", help="Weights archive to write (.npz)."),
) -> None:
    """Convert a checkpoint to the framework-free weights archive, running no code from the file."""
    from mrtpp.baselines.paths.neural_astar.weights import convert_checkpoint

    written = convert_checkpoint(checkpoint, out_file)
    typer.echo(f"wrote {written}")


@neural_astar_app.command("train")
def train(
    out_file: Path = typer.Option(..., "--out", help="Weights archive to write (.npz)."),
    maps: str = typer.Option("small,medium,large", "--maps", metavar="NAMES", help="Built-in maps (or map files) "
                             "to crop, comma-separated."),
    samples: int = typer.Option(800, "--samples", help="Training crops (each with its own start and goal)."),
    validation: int = typer.Option(100, "--validation", help="Validation crops."),
    epochs: int = typer.Option(50, "--epochs", help="Passes over the training crops."),
    batch: int = typer.Option(100, "--batch", help="Crops per optimiser step."),
    learning_rate: float = typer.Option(0.001, "--lr", help="RMSprop learning rate."),
    crop: int = typer.Option(32, "--crop", help="Crop side in cells."),
    seed: int = typer.Option(1234, "--seed", help="Seed of the crops and of the initial weights."),
    init: str = typer.Option("", "--init", metavar="NAME|FILE", show_default="random initial weights",
                             help="Start from these weights ('authors', 'mrtpp' or a file)."),
) -> None:
    """Train the encoder on crops of our maps, supervised by shortest paths (needs the neural extra)."""
    from mrtpp.baselines.paths.neural_astar.train import TrainingConfig, train_encoder

    config = TrainingConfig(maps=tuple(m.strip() for m in maps.split(",") if m.strip()), samples=samples,
                            validation=validation, epochs=epochs, batch=batch, learning_rate=learning_rate,
                            crop=crop, seed=seed, init=init or None)

    def report(epoch: int, metrics: dict) -> None:
        typer.echo(f"epoch {epoch:3d}: " + ", ".join(f"{k} {v:.4f}" for k, v in metrics.items()), err=True)

    result = train_encoder(config, out_file, progress=report)
    typer.echo(f"wrote {out_file}: {result['summary']}")


@neural_astar_app.command("evaluate")
def evaluate(
    weights: str = typer.Option("authors,mrtpp", "--weights", metavar="NAMES", help="Comma-separated weights: "
                                "authors, mrtpp or archive files."),
    maps: str = typer.Option("small,medium,large", "--maps", metavar="NAMES", help="Built-in maps (or map files) "
                             "to crop, comma-separated."),
    count: int = typer.Option(100, "--queries", help="Crops to evaluate on, one start/goal pair each."),
    samples: int = typer.Option(800, "--samples", help="Training crops drawn first (as `train` does)."),
    crop: int = typer.Option(32, "--crop", help="Crop side in cells."),
    seed: int = typer.Option(1234, "--seed", help="Seed of the crops (as `train`)."),
) -> None:
    """Exp (expansions saved against A*) and Opt (paths as short as A*'s) of weights on crops of our maps."""
    from mrtpp.baselines.paths.neural_astar.train import TrainingConfig, evaluate_weights

    config = TrainingConfig(maps=tuple(m.strip() for m in maps.split(",") if m.strip()), samples=samples,
                            validation=count, crop=crop, seed=seed)
    for name in (w.strip() for w in weights.split(",") if w.strip()):
        metrics = evaluate_weights(name, config, count)
        typer.echo(f"{name}: exp {100 * metrics['exp']:.1f}%, opt {100 * metrics['opt']:.1f}%, "
                   f"harmonic mean {100 * metrics['hmean']:.1f}% on {count} crops")


@neural_astar_app.command("timing")
def timing(
    env: str = typer.Option(..., "--env", help="A map of mrtpp/scenarios/paths.toml (small, medium, large)."),
    map_spec: str = typer.Option("", "--map", metavar="NAME|FILE", show_default="the scenario's",
                                 help="Another map for that env."),
    queries: int = typer.Option(100, "--queries", help="Seeded start/goal pairs (the first of Fig. 3's)."),
    full_repeats: int = typer.Option(3, "--full-repeats", help="Whole-grid encodings to time."),
    weights: str = typer.Option("authors", "--weights", metavar="NAME|FILE", help="authors, mrtpp or an archive "
                                "file."),
) -> None:
    """Where a Neural A* query's time goes: encoder windows, search + smoothing, and the whole-grid encoder.

    The pairs are the first --queries of the Fig. 3 experiment's (same seed); the grid settings are
    the scenario's. Also prints the mean path length and expansions, to compare weights on those pairs.
    """
    from mrtpp.experiments.neural_astar import time_neural_astar

    run = time_neural_astar(env, map_spec, queries, full_repeats, weights)
    nx, ny = run.cells
    typer.echo(f"{env} ({nx} x {ny} cells): map encoded once in {run.build_s:.1f} s; per query "
               f"(median of {queries}) {run.query_ms:.2f} ms = encoder windows "
               f"{run.encoder_ms:.2f} ms + search and smoothing {run.search_ms:.2f} ms; "
               f"whole-grid encoder (median of {full_repeats}, as encoder=full per query): "
               f"{run.full_grid_ms:.0f} ms; mean length {run.mean_length_m:.2f} m over "
               f"{run.paths} paths, mean expansions {run.mean_expansions:.0f}")
