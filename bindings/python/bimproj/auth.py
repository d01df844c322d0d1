# SPDX-License-Identifier: Apache-2.0
"""Signing of bimprojd commands (lcmtypes/command_t.lcm, DESIGN.md §5).

``mac = HMAC-SHA256(key[key_id], command LCM-encoded with mac = 32 zero bytes)``; a command
for a robot with an id (``lcm.robot_id``, channels ``ID/BIMPROJ_*``) has ``b"bimproj-robot:" ID
b"\n"`` in front of those bytes, so a command captured on robot A's channels and replayed on robot
B's is refused there (and one signed without a robot id works only on a daemon without one). The
daemon checks ``auth_utime`` against its wall clock (replay window) and refuses a nonce it
has seen within the window. Key files hold lines ``KEY_ID HEX_KEY`` and must be readable by
their owner only, exactly as the daemon requires.
"""

from __future__ import annotations

import hashlib
import hmac
import os
import secrets
import stat
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from . import msgs

MAC_BYTES = 32


class KeyFileError(ValueError):
    """A key file that is unreadable, too open, or malformed."""


def load_key_file(path: str | os.PathLike[str]) -> dict[str, bytes]:
    """Reads ``KEY_ID HEX_KEY`` lines (``#`` comments). Refuses a file that group or others
    may access, so a key cannot be used from a file that has leaked its permissions."""
    p = Path(path)
    try:
        fd = os.open(p, os.O_RDONLY | os.O_NOFOLLOW)
    except OSError as e:
        raise KeyFileError(f"key file {p}: {e.strerror}") from None
    with os.fdopen(fd, "r", encoding="utf-8") as f:
        mode = os.fstat(f.fileno()).st_mode
        if not stat.S_ISREG(mode):
            raise KeyFileError(f"key file {p}: not a regular file")
        if mode & 0o077:
            raise KeyFileError(f"key file {p} has mode {stat.S_IMODE(mode):04o}: group/others may read it (chmod 600 {p})")
        text = f.read()
    keys: dict[str, bytes] = {}
    for n, raw in enumerate(text.splitlines(), 1):
        line = raw.split("#", 1)[0].split()
        if not line:
            continue
        if len(line) != 2:
            raise KeyFileError(f"key file {p}: line {n}: expected 'KEY_ID HEX_KEY'")
        try:
            key = bytes.fromhex(line[1])
        except ValueError:
            raise KeyFileError(f"key file {p}: line {n}: key is not hex") from None
        if not 16 <= len(key) <= 64:
            raise KeyFileError(f"key file {p}: line {n}: key must be 16..64 bytes")
        if line[0] in keys:
            raise KeyFileError(f"key file {p}: line {n}: duplicate key id '{line[0]}'")
        keys[line[0]] = key
    if not keys:
        raise KeyFileError(f"key file {p}: no keys")
    return keys


def canonical_bytes(cmd: Any, robot_id: str = "") -> bytes:
    """The bytes the MAC covers: ``cmd`` encoded with ``mac`` set to zeros, for ``robot_id`` ("" =
    a daemon without a robot id). The encoding starts with command_t's fingerprint, never
    ``b"bimproj-"``, so the robot forms cannot equal each other or the bare one."""
    head = f"bimproj-robot:{msgs.channels.validate_robot_id(robot_id)}\n".encode() if robot_id else b""
    saved = cmd.mac
    try:
        cmd.mac = [0] * MAC_BYTES
        return head + bytes(cmd.encode())
    finally:
        cmd.mac = saved


def sign(cmd: Any, key: bytes, robot_id: str = "") -> Any:
    """Sets ``cmd.mac`` in place for the robot ``robot_id`` (auth fields must already be set) and
    returns ``cmd``."""
    digest = hmac.new(key, canonical_bytes(cmd, robot_id), hashlib.sha256).digest()
    # LCM int8_t arrays are signed in Python.
    cmd.mac = [b - 256 if b > 127 else b for b in digest]
    return cmd


def make_command(
    verb: str,
    args: Sequence[str] = (),
    *,
    key: bytes,
    key_id: str,
    goal_id: str = "",
    now_us: int | None = None,
    nonce: int | None = None,
    robot_id: str = "",
) -> Any:
    """A ``command_t`` signed for ``robot_id`` ("" = a daemon without one): ``utime`` and
    ``auth_utime`` are the wall clock [us] unless given, ``nonce`` a random int64 unless given."""
    cmd = msgs.TYPES["command_t"]()
    now = int(time.time() * 1e6) if now_us is None else int(now_us)
    cmd.utime = now
    cmd.verb = verb
    cmd.args = list(args)
    cmd.num_args = len(cmd.args)
    cmd.goal_id = goal_id
    cmd.key_id = key_id
    cmd.auth_utime = now
    cmd.nonce = secrets.randbits(63) if nonce is None else int(nonce)
    return sign(cmd, key, robot_id)


def verify(cmd: Any, key: bytes, robot_id: str = "") -> bool:
    """True when ``cmd.mac`` is the MAC of ``cmd`` under ``key`` for ``robot_id`` (time and nonce
    not checked)."""
    want = hmac.new(key, canonical_bytes(cmd, robot_id), hashlib.sha256).digest()
    got = bytes((b + 256) % 256 for b in cmd.mac)
    return hmac.compare_digest(want, got)
