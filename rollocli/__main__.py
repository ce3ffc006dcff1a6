"""``python -m rollocli`` runs the ``rollo`` command."""

from rollocli.cli.main import cli

cli()
