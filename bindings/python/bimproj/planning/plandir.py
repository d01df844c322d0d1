# SPDX-License-Identifier: Apache-2.0
"""The plan directory is written whole or not at all.

``bimproj plan`` builds the new directory beside the target (``.NAME.XXXXXXXX.tmp`` in the same
parent, so the final step is a rename on one file system), fsyncs it, then swaps it in:
``renameat2(RENAME_EXCHANGE)`` when the kernel and file system offer it (readers — ``publish``,
the simulator — see either the old or the new directory, never a mix or none), else two renames
(the old directory is moved aside first: a moment without one, never a half-written one). On any
failure the previous plan directory is left exactly as it was, the temporary directory is
removed, and so are parent directories this call created.

An existing target that holds anything but plan files is refused rather than replaced: swapping
``--out ~/work`` would otherwise delete the user's files.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import os
import secrets
import shutil
from collections.abc import Callable, Iterator
from pathlib import Path

from ..errors import Status
from .errors import PlanningError

#: What ``bimproj plan`` writes; only a directory holding nothing else may be replaced. The
#: ``*.tmp`` names are the per-file temporaries of earlier versions (left by a failed write).
PLAN_FILES = frozenset({"plan.json", "site.bpmap", "plan.png"})


class PlanOutputError(PlanningError):
    """``--out`` cannot become the plan directory (a file, under a file, not writable, full,
    or a directory with other files in it). Exit code 1, as documented in docs/plan.md."""

    status = Status.IO


def _why(err: OSError) -> str:
    return err.strerror or str(err) or type(err).__name__


def _is_plan_leftover(name: str) -> bool:
    return name in PLAN_FILES or (name.endswith(".tmp") and any(name.lstrip(".").startswith(f) for f in PLAN_FILES))


def check_target(out: Path) -> None:
    """Fail early (before any planning) when ``out`` can never become the plan directory.

    Has no side effect: nothing is created. Raises :class:`PlanOutputError`."""
    if out.name in ("", ".", ".."):
        raise PlanOutputError(f"{out}: give --out a directory name of its own (not '.' or '..')")
    try:
        st_mode = os.stat(out).st_mode
    except FileNotFoundError:
        st_mode = None
    except NotADirectoryError:
        raise PlanOutputError(f"{out}: cannot create the plan directory: {_file_ancestor(out)} is a file") from None
    except OSError as e:
        raise PlanOutputError(f"{out}: cannot use as the plan directory: {_why(e)}") from None
    if st_mode is not None:
        import stat

        if not stat.S_ISDIR(st_mode):
            raise PlanOutputError(f"{out}: exists and is not a directory (give --out a new or a plan directory)")
        try:
            foreign = sorted(n for n in os.listdir(out) if not _is_plan_leftover(n))
        except OSError as e:
            raise PlanOutputError(f"{out}: cannot read the plan directory: {_why(e)}") from None
        if foreign:
            shown = ", ".join(foreign[:3]) + (" ..." if len(foreign) > 3 else "")
            raise PlanOutputError(f"{out}: not a plan directory (it holds {shown}); it would be replaced "
                                  "whole: give --out a new or a plan directory")
    anc = _existing_ancestor(out.parent)
    if not anc.is_dir():
        raise PlanOutputError(f"{out}: cannot create the plan directory: {anc} is a file")
    # access() honours read-only mounts even for root (EROFS); mode bits root ignores are
    # caught when the directory is really made.
    if not os.access(anc, os.W_OK | os.X_OK):
        raise PlanOutputError(f"{out}: cannot create the plan directory: {anc} is not writable")


def _existing_ancestor(p: Path) -> Path:
    p = Path(os.path.abspath(p))
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def _file_ancestor(p: Path) -> Path:
    q = Path(os.path.abspath(p))
    for a in [*reversed(q.parents), q]:
        if a.exists() and not a.is_dir():
            return a
    return q


def _mkdirs(d: Path) -> list[Path]:
    """mkdir -p, returning the directories it made (deepest last) so a failure can undo them."""
    made: list[Path] = []
    missing = []
    q = Path(os.path.abspath(d))
    while not q.exists():
        missing.append(q)
        q = q.parent
    for m in reversed(missing):
        os.mkdir(m)
        made.append(m)
    return made


def _fsync_path(p: Path, directory: bool = False) -> None:
    fd = os.open(p, os.O_RDONLY | (os.O_DIRECTORY if directory else 0))
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two paths (Linux renameat2). False when the system cannot."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    fn.restype = ctypes.c_int
    if fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    e = ctypes.get_errno()
    if e in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False
    raise OSError(e, os.strerror(e), str(b))


@contextlib.contextmanager
def _undo_on_error(made: list[Path], tmp: Path | None) -> Iterator[None]:
    try:
        yield
    except BaseException:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
        for d in reversed(made):
            with contextlib.suppress(OSError):
                os.rmdir(d)
        raise


def write_plan_dir(out: Path, fill: Callable[[Path], None]) -> None:
    """Make ``out`` hold exactly what ``fill(tmp_dir)`` writes into a fresh directory, atomically.

    ``fill`` may raise anything; the error propagates (an OSError as :class:`PlanOutputError`)
    after the temporary directory is removed. ``out`` is untouched unless this returns."""
    check_target(out)
    # a symlinked --out: replace the directory it names, not the link
    out = Path(os.path.realpath(out) if os.path.islink(out) else os.path.abspath(out))
    parent = out.parent
    try:
        made = _mkdirs(parent)
    except OSError as e:
        raise PlanOutputError(f"{out}: cannot create the plan directory: {_why(e)}") from None
    tmp: Path | None = None
    try:
        with _undo_on_error(made, None):
            for _ in range(16):
                cand = parent / f".{out.name}.{secrets.token_hex(4)}.tmp"
                try:
                    os.mkdir(cand, 0o777)  # the umask applies, as for any directory the user makes
                except FileExistsError:
                    continue
                tmp = cand
                break
            else:
                raise OSError(errno.EEXIST, "no free temporary name", str(parent))
        with _undo_on_error(made, tmp):
            fill(tmp)
            for name in os.listdir(tmp):
                _fsync_path(tmp / name)
            _fsync_path(tmp, directory=True)
            if os.path.lexists(out):
                if not _exchange(tmp, out):
                    old = parent / f".{out.name}.{secrets.token_hex(4)}.old"
                    os.rename(out, old)
                    try:
                        os.rename(tmp, out)
                    except OSError:
                        os.rename(old, out)
                        raise
                    tmp = old
                # tmp now holds the previous plan: gone once the new one is in place
                shutil.rmtree(tmp, ignore_errors=True)
            else:
                os.rename(tmp, out)
            with contextlib.suppress(OSError):
                _fsync_path(parent, directory=True)
    except OSError as e:
        name = os.path.basename(str(getattr(e, "filename", "") or ""))
        where = f" (writing {name})" if name in PLAN_FILES else ""
        raise PlanOutputError(f"{out}: cannot write the plan directory: {_why(e)}{where}") from None
