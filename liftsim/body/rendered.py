"""Rendered URDFs kept in the cache folder, so a new process skips xacro.

Rendering the xacro costs a new process about 0.2 s (xacrodoc, xacro and the
lookup of the example-robot-data share folder), a sixth of a warm
``liftsim solve``. The text depends only on the xacro file, the arguments and
the installation the mesh paths point into, so it is stored under a hash of
those (``urdf_<key>.urdf`` in :func:`liftsim.cache_folder.cache_directory`).

A stored text whose mesh files have gone (the venv was rebuilt elsewhere) is
rendered again. A folder that cannot be written only costs the render.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import os
import re
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

from liftsim.cache_folder import cache_directory

#: Bump when the way a URDF is rendered changes without the xacro changing.
FORMAT = 1
_MESH = re.compile(r'filename="file://([^"]+)"')


def _renderer_identity() -> str:
    # Where xacrodoc lives and when it was installed, found without importing it.
    spec = importlib.util.find_spec("xacrodoc")
    origin = spec.origin if spec is not None and spec.origin else ""
    with contextlib.suppress(OSError):
        return f"{origin}:{os.stat(origin).st_mtime_ns}"
    return origin


def render_key(xacro: Path, arguments: dict[str, str]) -> str:
    """The hash a rendered URDF is stored under.

    Args:
        xacro: the xacro file (its text is hashed)
        arguments: the xacro arguments, as rendered
    """
    parts = [f"format={FORMAT}", sys.prefix, _renderer_identity(), xacro.read_text(),
             *(f"{k}={v}" for k, v in sorted(arguments.items()))]
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()[:32]


def _meshes_exist(urdf: str) -> bool:
    return all(Path(path).is_file() for path in _MESH.findall(urdf))


def cached_render(xacro: Path, arguments: dict[str, str], render: Callable[[], str],
                  folder: Path | None = None) -> str:
    """The URDF of ``xacro`` with ``arguments``: from the cache folder, else rendered and kept.

    Args:
        xacro: the xacro file
        arguments: its arguments (part of the key)
        render: renders the URDF text when it is not stored
        folder: the cache folder (default :func:`~liftsim.cache_folder.cache_directory`)
    """
    folder = cache_directory() if folder is None else folder
    path = folder / f"urdf_{render_key(xacro, arguments)}.urdf"
    with contextlib.suppress(OSError, UnicodeDecodeError):
        text = path.read_text()
        if text.startswith("<") and _meshes_exist(text):
            return text
    text = render()
    with contextlib.suppress(OSError):
        folder.mkdir(parents=True, exist_ok=True)
        # Written aside and renamed: a concurrent reader sees all of it or nothing.
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".urdf-", suffix=".tmp")
        try:
            with os.fdopen(fd, "w") as out:
                out.write(text)
            os.replace(tmp, path)
        finally:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
    return text
