"""``liftsim cache``: where the compiled kernels are, how big, and clearing them."""

from __future__ import annotations

import argparse
from typing import Any

from liftsim.cli._exit import EXIT_OK
from liftsim.ocp import cache


def _cmd_cache(args: argparse.Namespace) -> int:
    if args.clear:
        before = cache.clear()
        print(f"cleared {sum(before.counts.values())} files ({before.total_bytes / 1e6:.1f} MB) "
              f"from {before.folder}")
    else:
        print(cache.contents().summary())
    return EXIT_OK


def register(sub: Any) -> None:
    """Add ``cache`` to the ``liftsim`` subcommands."""
    p = sub.add_parser("cache", help="show or clear the compiled-kernel cache",
                       description="Show the kernel cache folder (LIFTSIM_CACHE_DIR) and what "
                       "it holds, or clear it; every file is rebuilt on demand.")
    p.add_argument("--clear", action="store_true", help="delete every cached file")
    p.set_defaults(func=_cmd_cache)
