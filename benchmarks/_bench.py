"""Command-line pieces shared by the benchmark scripts of ``make bench``."""

from __future__ import annotations

import argparse
import os

__all__ = ["add_quick_flag"]


def add_quick_flag(parser: argparse.ArgumentParser, help: str) -> None:
    """Add the ``--quick`` switch of a benchmark, on by default if ``GRANSEG_BENCH_QUICK`` is set.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The script's parser.
    help : str
        What ``--quick`` shortens, for ``--help``.
    """
    parser.add_argument(
        "--quick",
        action="store_true",
        default=os.environ.get("GRANSEG_BENCH_QUICK", "") not in ("", "0"),
        help=help,
    )
