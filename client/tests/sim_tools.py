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
    return free_ports(1)[0]


def free_ports(n) -> list:
    """n distinct free loopback ports: all held open at once, so that none is handed out twice."""
    held = [socket.socket() for _ in range(n)]
    try:
        for s in held:
            s.bind(("127.0.0.1", 0))
        return [s.getsockname()[1] for s in held]
    finally:
        for s in held:
            s.close()
