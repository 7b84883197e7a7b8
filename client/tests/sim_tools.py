"""Finding the native programs of a build for tests that run them."""

import os
import pathlib
import shutil
import socket

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def program(name: str, relative: str) -> str:
    """Path of a built program: $MVALIGN_BUILD/<relative>, the default build/, or PATH."""
    build = pathlib.Path(os.environ.get("MVALIGN_BUILD", ROOT / "build"))
    path = build / relative
    if path.is_file():
        return str(path)
    found = shutil.which(name)
    if not found:
        pytest.skip(f"{name} not built (set MVALIGN_BUILD to the CMake build folder)")
    return found


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]
