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
    """A click group whose sub-commands are imported on first use.

    Parameters
    ----------
    name : str, optional
        The group's name.
    commands : dict or sequence of click.Command, optional
        Sub-commands registered at once (the lazy ones are in ``COMMANDS``).
    invoke_without_command : bool, optional
        Run the group callback when no sub-command is given.
    no_args_is_help : bool, optional
        Print the help when no argument is given.
    subcommand_metavar : str, optional
        How the sub-command appears in the usage line.
    chain : bool, optional
        Allow several sub-commands in one call.
    result_callback : callable, optional
        Called with the sub-commands' return values.
    **kwargs : object
        Further :class:`click.Command` arguments.
    """

    def invoke(self, ctx: click.Context) -> object:
        """Refuse empty output names, note a document bound for stdout, then run.

        Parameters
        ----------
        ctx : click.Context
            The group's context.

        Returns
        -------
        object
            What the sub-command returns.
        """
        rest = [*getattr(ctx, "_protected_args", []), *ctx.args]
        _refuse_empty_outputs(rest)
        ctx.meta["railmodal.document_to_stdout"] = _writes_to_stdout(rest)
        return super().invoke(ctx)

    def list_commands(self, ctx: click.Context) -> list[str]:
        """Return the names of all sub-commands, the lazy ones included.

        Parameters
        ----------
        ctx : click.Context
            The group's context.

        Returns
        -------
        list of str
            Sorted command names.
        """
        return sorted(set(super().list_commands(ctx)) | set(COMMANDS))

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        """Return a sub-command, importing its module on first use.

        Parameters
        ----------
        ctx : click.Context
            The group's context.
        cmd_name : str
            The command name.

        Returns
        -------
        click.Command or None
            The command, or None for an unknown name.
        """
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
    if ctx.meta.get("railmodal.document_to_stdout"):
        # A document goes to stdout: tables and summaries go to stderr so it stays clean.
        ctx.obj.messages_to_stderr = True
    if verbose:
        logging.basicConfig(
            level=logging.DEBUG if verbose > 1 else logging.INFO,
            format="%(levelname)s %(name)s: %(message)s",
            stream=sys.stderr,
        )


def _internal_error(exc: BaseException) -> None:
    """One line for a bug (exit 1); ``-vv`` logs the traceback."""
    logging.getLogger("railmodal").debug("internal error", exc_info=exc)
    click.echo(
        f"railmodal: internal error: {type(exc).__name__}: {_one_line(str(exc))} (please "
        "report it; -vv shows the traceback)",
        err=True,
    )
    sys.exit(1)


def _one_line(text: str) -> str:
    """``text`` with line breaks and other control characters escaped (one line)."""
    return "".join(c if c.isprintable() or c == "\t" else repr(c)[1:-1] for c in text)


#: Options whose value ``-`` sends a document to standard output.
_DOCUMENT_OPTIONS = ("--json", "--csv", "--report", "--out", "--stabilization", "--chart", "--plot")


#: Options that name an output file or folder.
_OUTPUT_OPTIONS = (*_DOCUMENT_OPTIONS, "--vtu", "--plots", "--shapes-dir", "--store")


def _refuse_empty_outputs(args: list[str]) -> None:
    """Refuse an output option given an empty name (``--json ''``) before anything runs."""
    for i, arg in enumerate(args):
        option, equals, value = arg.partition("=")
        if option not in _OUTPUT_OPTIONS:
            continue
        if not equals:
            if i + 1 >= len(args):
                continue
            value = args[i + 1]
        if not value.strip():
            raise click.UsageError(f"{option}: empty file name; expected a path")


def _writes_to_stdout(args: list[str]) -> bool:
    """True if one of the document options in ``args`` is given the value ``-``."""
    for i, arg in enumerate(args):
        if arg in _DOCUMENT_OPTIONS and i + 1 < len(args) and args[i + 1] == "-":
            return True
        if any(arg == f"{option}=-" for option in _DOCUMENT_OPTIONS):
            return True
    return False


def main(argv: list[str] | None = None) -> None:
    """Run the console script; input errors become exit code 2.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default ``sys.argv[1:]``).

    Raises
    ------
    SystemExit
        Always, with the command's exit code (2 for bad input, one line on stderr).
    """
    try:
        cli.main(args=argv, prog_name="railmodal", standalone_mode=False)
    except click.exceptions.Abort:
        click.echo("railmodal: aborted", err=True)
        sys.exit(130)
    except click.UsageError as exc:
        # One line, like every other input error (click's own form has three).
        where = f" (see `{exc.ctx.command_path} --help`)" if exc.ctx is not None else ""
        click.echo(f"railmodal: error: {exc.format_message()}{where}", err=True)
        sys.exit(exc.exit_code)
    except click.ClickException as exc:
        click.echo(f"railmodal: error: {exc.format_message()}", err=True)
        sys.exit(exc.exit_code)
    except click.exceptions.Exit as exc:
        sys.exit(exc.exit_code)
    except InputError as exc:
        click.echo(f"railmodal: error: {_one_line(str(exc))}", err=True)
        sys.exit(2)
    except RailmodalError as exc:
        click.echo(f"railmodal: error: {_one_line(str(exc))}", err=True)
        sys.exit(1)
    except KeyboardInterrupt:
        click.echo("railmodal: interrupted", err=True)
        sys.exit(130)
    except OSError as exc:
        # The file system refused something (a permission, a full disk, a vanished file):
        # the user's environment, not a bug; one line naming the file.
        name = f"{exc.filename}: " if exc.filename else ""
        click.echo(f"railmodal: error: {_one_line(f'{name}{exc.strerror or exc}')}", err=True)
        sys.exit(2)
    except ValueError as exc:
        if "null byte" not in str(exc):
            _internal_error(exc)
        click.echo("railmodal: error: a file name contains a NUL character", err=True)
        sys.exit(2)
    except Exception as exc:  # the last line of defence against tracebacks
        _internal_error(exc)
    sys.exit(0)
