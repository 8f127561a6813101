"""``mrtpp neural-astar``: convert the authors' checkpoint to our weights archive, train our own."""

from __future__ import annotations

from pathlib import Path

import typer

neural_astar_app = typer.Typer(no_args_is_help=True, help="Neural A* weights: convert a checkpoint, train.")


@neural_astar_app.command("convert")
def convert(
    checkpoint: Path = typer.Argument(..., metavar="CKPT", help="PyTorch (Lightning) checkpoint of the "
                                      "authors' CNN encoder, e.g. mazes_032_moore_c8.ckpt."),
    out_file: Path = typer.Option(..., "--out", help="Weights archive to write (.npz)."),
) -> None:
    """Convert a checkpoint to the framework-free weights archive, running no code from the file."""
    from mrtpp.neural.weights import convert_checkpoint

    written = convert_checkpoint(checkpoint, out_file)
    typer.echo(f"wrote {written}")


@neural_astar_app.command("train")
def train(
    out_file: Path = typer.Option(..., "--out", help="Weights archive to write (.npz)."),
    maps: str = typer.Option("small,medium,large", "--maps", help="Built-in maps (or map files) to crop."),
    samples: int = typer.Option(800, "--samples", help="Training crops (each with its own start and goal)."),
    validation: int = typer.Option(100, "--validation", help="Validation crops."),
    epochs: int = typer.Option(50, "--epochs", help="Passes over the training crops."),
    batch: int = typer.Option(100, "--batch", help="Crops per optimiser step."),
    learning_rate: float = typer.Option(0.001, "--lr", help="RMSprop learning rate."),
    crop: int = typer.Option(32, "--crop", help="Crop side in cells."),
    seed: int = typer.Option(1234, "--seed", help="Seed of the crops and of the initial weights."),
    init: str = typer.Option("", "--init", help="Start from these weights ('authors', 'mrtpp' or a file); "
                             "default: random initial weights."),
) -> None:
    """Train the encoder on crops of our maps, supervised by shortest paths (needs the neural extra)."""
    from mrtpp.neural.train import TrainingConfig, train_encoder

    config = TrainingConfig(maps=tuple(m.strip() for m in maps.split(",") if m.strip()), samples=samples,
                            validation=validation, epochs=epochs, batch=batch, learning_rate=learning_rate,
                            crop=crop, seed=seed, init=init or None)

    def report(epoch: int, metrics: dict) -> None:
        typer.echo(f"epoch {epoch:3d}: " + ", ".join(f"{k} {v:.4f}" for k, v in metrics.items()), err=True)

    result = train_encoder(config, out_file, progress=report)
    typer.echo(f"wrote {out_file}: {result['summary']}")
