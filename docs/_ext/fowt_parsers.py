"""The argparse parsers of the `fowt` commands, for sphinx-argparse (`:module: fowt_parsers`).

A command builds its parser inside its `main`, wherever that is; rather than ask every command
to expose a builder, this runs the command's entry point (`fowt_control.cli.COMMANDS`) with
`parse_args` replaced by a stop that hands back the parser it was called on. So the page shows
the parser the command really uses, and a new option appears without editing the page.

`fowt analyze NAME` is one parser per analysis (`fowt_control.commands.analyze.ANALYSES`):
the attribute `analyze_root_locus` is `fowt analyze root-locus`'s.
"""

from __future__ import annotations

import argparse
import importlib
from unittest import mock


class _Caught(BaseException):            # BaseException: no command's `except` takes it
    def __init__(self, parser):
        super().__init__()
        self.parser = parser


def _catch(self, *args, **kwargs):
    raise _Caught(self)


def parser_of(command: str, *argv: str) -> argparse.ArgumentParser:
    """The parser `fowt COMMAND ARGV...` parses its options with."""
    from fowt_control.cli import COMMANDS

    module, func, _ = COMMANDS[command]
    entry = getattr(importlib.import_module(module), func)
    with mock.patch.object(argparse.ArgumentParser, "parse_args", _catch), \
            mock.patch.object(argparse.ArgumentParser, "parse_known_args", _catch), \
            mock.patch.object(argparse.ArgumentParser, "parse_intermixed_args", _catch):
        try:
            entry([*argv, "--help"])
        except _Caught as caught:
            return rst_escaped(caught.parser)
    raise RuntimeError(f"fowt {command} {' '.join(argv)}: no parser was asked to parse")


def _escape(text):
    """Plain help text as reStructuredText (sphinx-argparse's markup): `*`, `_`, `|` and
    backquotes stand for themselves."""
    if not text:
        return text
    for char in "\\*_|`":
        text = text.replace(char, "\\" + char)
    return text


def rst_escaped(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    parser.description, parser.epilog = _escape(parser.description), _escape(parser.epilog)
    for action in parser._actions:
        if action.help is not argparse.SUPPRESS:
            action.help = _escape(action.help)
    return parser


def analyses() -> list[str]:
    from fowt_control.commands.analyze import ANALYSES

    return list(ANALYSES)


def __getattr__(name: str):
    """`simulate` -> a function returning `fowt simulate`'s parser; `analyze_sweep` likewise."""
    if name.startswith("__"):
        raise AttributeError(name)
    command, _, analysis = name.partition("_")
    argv = (analysis.replace("_", "-"),) if analysis else ()
    return lambda: parser_of(command, *argv)
