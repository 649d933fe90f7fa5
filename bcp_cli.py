"""The ``bcp`` command: the root above the three layers.

Each layer contributes its sub-commands through a ``register(subparsers)`` function in its own
``cli`` module (``bcpmat.cli_drive``, ``fits.cli``, ``impact.cli``); this module only collects them,
so ``bcpmat`` names no layer above it.  ``register`` must only build argparse parsers; heavy
imports (numba kernels, pandas, matplotlib) happen inside the handlers so that ``bcp --help``
starts fast.

Errors: every library error (:class:`bcpmat.errors.BcpError`) and every bad-input error
(``ValueError``, ``OSError``) becomes one line ``bcp COMMAND: error: ...`` on stderr with exit code 1;
anything else is reported as an internal error in one line (exit code 2).  ``bcp --debug ...``
shows the full traceback instead.
"""
from __future__ import annotations

import argparse
import importlib
import sys

__all__ = ["main", "build_parser", "PLUGIN_MODULES"]

#: modules that contribute sub-commands, in help order
PLUGIN_MODULES = ("bcpmat.cli_drive", "fits.cli", "fits.cli_impact", "impact.cli")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="bcp",
        description="Polymer micro-particle mechanics at ultra-high strain rates "
        "(constitutive drivers, calibration, diagnostics, impact FE).",
    )
    parser.add_argument("--debug", action="store_true",
                        help="show the Python traceback of an error instead of a one-line message")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in PLUGIN_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "handler", None):
        parser.print_help()
        return 2
    from bcpmat.errors import BcpError

    try:
        return int(args.handler(args) or 0)
    except KeyboardInterrupt:
        print(f"bcp {args.command}: interrupted", file=sys.stderr)
        return 130
    except (BcpError, ValueError, OSError) as exc:
        if args.debug:
            raise
        msg = " ".join(str(exc).split()) or type(exc).__name__
        print(f"bcp {args.command}: error: {msg}", file=sys.stderr)
        return 1
    except Exception as exc:  # noqa: BLE001 - a bug: still one line unless --debug
        if args.debug:
            raise
        print(f"bcp {args.command}: internal error: {type(exc).__name__}: {exc} "
              f"(run 'bcp --debug {args.command} ...' for the traceback)", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
