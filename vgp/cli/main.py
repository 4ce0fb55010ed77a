"""The ``vgp`` command line. ``main(argv)`` returns the exit code: 0 with a plan, 1 without one,
2 on bad input (one ``file:line:col: message`` line, never a traceback).

Every command is a module of this package with an ``add_parser(sub)``; the modules import
light (the planner, MuJoCo and OpenCV load when a command runs), so ``vgp --help`` is fast."""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

from vgp import __version__
from vgp.cli.common import EXIT_BAD_INPUT, Parser
from vgp.errors import InputError, VgpError, one_line

EXIT_STDOUT_CLOSED = 141

# command -> its module in this package; imported when its parser is built.
COMMANDS = {"solve": "solve", "validate": "validate", "export-pddl": "export_pddl",
            "generate": "generate", "import-brp": "import_brp", "execute": "execute",
            "observe": "observe", "vision": "vision", "run": "run",
            "experiment": "experiment", "stats": "stats"}


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser of every command, or of ``only`` (start-up: ``vgp solve`` need not import
    and build the other ten; ``vgp --help`` and a mistyped command get them all)."""
    p = Parser(prog="vgp", description="Vision Guided Planner: plan, validate and convert "
               "robot pick-and-place problems (PDDL domains, YAML scenarios), execute them on "
               "a simulated arm, watch them with a camera and replan.")
    p.add_argument("--version", action="version", version=f"vgp {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=Parser)
    for command, module in COMMANDS.items():
        if only is None or command == only:
            importlib.import_module(f"vgp.cli.{module}").add_parser(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args_in = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(args_in[0] if args_in and args_in[0] in COMMANDS else None)
    try:
        args = parser.parse_args(args_in)  # --help writes too
        code: int = args.func(args)
        sys.stdout.flush()  # a closed pipe shows here, not in the interpreter's exit flush
        return code
    except InputError as e:
        sys.stderr.write(f"{e.location_message()}\n")
        return EXIT_BAD_INPUT
    except VgpError as e:
        sys.stderr.write(f"vgp: error: {one_line(str(e))}\n")
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        return _stdout_closed()


def _stdout_closed() -> int:
    """The reader of our output went away (``vgp stats | head``): end quietly with the
    status a shell gives a tool that SIGPIPE ended (128 + 13), as ``cat`` or ``yes`` end.
    Python flushes stdout again at exit, which would raise anew, so devnull takes its place
    (the recipe of the ``signal`` module's documentation)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # stdout is no real file (a test's capture): nothing to flush
        pass
    return EXIT_STDOUT_CLOSED


if __name__ == "__main__":
    sys.exit(main())
