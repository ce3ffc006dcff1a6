"""The ``rollo`` command group and the error boundary of the whole program."""

from __future__ import annotations

import errno
import os
import sys
from collections.abc import Callable
from typing import Any

import click

from rollocli import __version__
from rollocli.errors import RolloError

__all__ = ["cli", "fail", "run_guarded"]


def fail(error: RolloError) -> None:
    """Print one ``error: …`` line to stderr and exit with the error's code."""
    click.echo(f"error: {error}", err=True)
    sys.exit(error.exit_code)


def run_guarded(func: Callable[[], Any]) -> Any:
    """Run a command body, turning any :class:`RolloError` into one line and an exit code."""
    try:
        return func()
    except RolloError as error:
        fail(error)
    except KeyboardInterrupt:
        click.echo("error: interrupted", err=True)
        sys.exit(130)
    except OSError as error:
        # The environment failed under a running command (disk full, a folder removed): one line.
        where = f"{error.filename}: " if error.filename else ""
        ctx = click.get_current_context(silent=True)
        outputs = [] if ctx is None else ctx.meta.get("rollo.output_files", [])
        if not where and outputs:
            where = f"writing {', '.join(outputs)}: "
        click.echo(f"error: {where}{error.strerror or error}", err=True)
        sys.exit(1)
    return None


class _Group(click.Group):
    """Keep commands in the order the product describes them, not alphabetical."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return list(self.commands)

    def main(self, *args: Any, **kwargs: Any) -> Any:
        """Click's own usage errors as one ``error:`` line (exit 2), like every other bad input."""
        if not kwargs.get("standalone_mode", True):
            return super().main(*args, **kwargs)
        kwargs["standalone_mode"] = False
        try:
            result = super().main(*args, **kwargs)
        except click.UsageError as error:
            where = error.ctx.command_path if error.ctx is not None else "rollo"
            # A bad value names its option already; a malformed command line gets the pointer.
            hint = "" if isinstance(error, click.BadParameter) else f" (see '{where} --help')"
            click.echo(f"error: {error.format_message()}{hint}", err=True)
            sys.exit(error.exit_code)
        except click.ClickException as error:
            error.show()
            sys.exit(error.exit_code)
        except click.Abort:
            click.echo("error: aborted", err=True)
            sys.exit(1)
        except OSError as error:
            if error.errno != errno.EPIPE:
                raise
            # Output piped into `head`: stop quietly. Python's own recipe (the signal module's
            # "Note on SIGPIPE"): point stdout at /dev/null so the interpreter's final flush
            # cannot raise again. click's PacifyFlushWrapper did this but is private from 8.5.
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            sys.exit(1)
        sys.exit(result if isinstance(result, int) else 0)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="rollo")
def cli() -> None:
    """rollo: plan, simulate, fly and analyse a hybrid rolling/flying quadrotor.

    \b
    Examples:
      rollo tune step-response --axis all --out runs/tune
      rollo analyse flight.ulg --json
    """


def _register() -> None:
    from rollocli.cli import registry  # noqa: PLC0415  (after cli exists)

    for command in registry.commands():
        cli.add_command(command)


_register()
