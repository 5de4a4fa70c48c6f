"""Command-line options every tool shares (stdlib only: a tool's ``--help`` stays fast)."""

from __future__ import annotations

import argparse


def add_param_argument(p: argparse.ArgumentParser, help_text: str) -> None:
    """The repeatable ``--param NAME=VALUE`` option (into ``args.params``) of every tool."""
    p.add_argument(
        "--param", dest="params", action="append", default=[], metavar="NAME=VALUE", help=help_text
    )
