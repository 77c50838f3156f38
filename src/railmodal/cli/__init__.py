"""The ``railmodal`` command line.

Thin: every command parses options, calls the numerical core and writes results. Sub-
command groups live in their own modules and are imported only when used. Errors caused
by the input are printed as one line on stderr and exit with code 2.
"""

from __future__ import annotations

import importlib
import logging
import sys

import click

from railmodal._version import __version__
from railmodal.cli._common import CliState
from railmodal.errors import InputError, RailmodalError

#: Sub-commands: name -> "module:attribute" (a click command or group), imported lazily.
COMMANDS: dict[str, str] = {
    "vehicle": "railmodal.cli.vehicle:vehicle",
    "identify": "railmodal.cli.identify:identify",
    "data": "railmodal.cli.data:data",
    "oma": "railmodal.cli.oma:oma",
    "fem": "railmodal.cli.fem:fem",
    "plan": "railmodal.cli.plan:plan",
    "correlate": "railmodal.cli.plan:correlate",
    "demo": "railmodal.cli.demo:demo",
    "batch": "railmodal.cli.batch:batch",
}


class LazyGroup(click.Group):
    """A click group whose sub-commands are imported on first use."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(set(super().list_commands(ctx)) | set(COMMANDS))

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        # A command whose module is missing or broken fails loudly (ImportError), never hides.
        if cmd_name in COMMANDS:
            module_name, attribute = COMMANDS[cmd_name].split(":")
            return getattr(importlib.import_module(module_name), attribute)
        return super().get_command(ctx, cmd_name)


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="railmodal")
@click.option("-q", "--quiet", is_flag=True, help="No progress bars or summaries.")
@click.option("-v", "--verbose", count=True, help="Log details (repeat for debug).")
@click.pass_context
def cli(ctx: click.Context, quiet: bool, verbose: int) -> None:
    """railmodal: modal analysis and frequency planning of railway vehicles.

    All quantities are SI (m, kg, s, N, Hz, rad) unless an option says otherwise.
    """
    ctx.obj = CliState(quiet=quiet, verbose=verbose)
    if verbose:
        logging.basicConfig(
            level=logging.DEBUG if verbose > 1 else logging.INFO,
            format="%(levelname)s %(name)s: %(message)s",
            stream=sys.stderr,
        )


def main(argv: list[str] | None = None) -> None:
    """Entry point of the console script; maps input errors to exit code 2."""
    try:
        cli.main(args=argv, prog_name="railmodal", standalone_mode=False)
    except click.exceptions.Abort:
        click.echo("railmodal: aborted", err=True)
        sys.exit(130)
    except click.ClickException as exc:
        exc.show()
        sys.exit(exc.exit_code)
    except click.exceptions.Exit as exc:
        sys.exit(exc.exit_code)
    except InputError as exc:
        click.echo(f"railmodal: error: {exc}", err=True)
        sys.exit(2)
    except RailmodalError as exc:
        click.echo(f"railmodal: error: {exc}", err=True)
        sys.exit(1)
    except KeyboardInterrupt:
        click.echo("railmodal: interrupted", err=True)
        sys.exit(130)
    sys.exit(0)
