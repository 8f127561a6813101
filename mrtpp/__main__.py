"""``python -m mrtpp`` runs the command line."""

from mrtpp.cli import main

main()
