"""Output folders written whole or not at all (issue 13).

A run's outputs (``run.npz``, ``summary.json``, ``plots/``, a recording inside the folder)
are written into a hidden staging folder beside the destination, then put in its place in one
step: on Linux by exchanging the two folders atomically (``renameat2`` with
``RENAME_EXCHANGE``), elsewhere, and where the destination does not exist yet, by renames.
The old folder is removed after the exchange. A ``kill -9`` at any instant therefore leaves
the destination holding either the previous complete result or the new complete one, never a
mix, a truncated file or an empty PNG; no file of an older run survives beside a new one.
A staging folder that a killed process left behind is removed by the next write there.

A file written outside a folder (``--rrd elsewhere.rrd``) goes through a temporary sibling
and ``os.replace``.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import errno
import os
import shutil
import uuid
from collections.abc import Callable, Iterator
from pathlib import Path

from ddarm.errors import InputError, RunFailedError

_STAGE = ".{name}.partial-"
_RENAME_EXCHANGE = 2  # linux/fs.h


class OutputError(RunFailedError):
    """The outputs could not be written (a full disk, a folder that became unwritable): exit
    code 1; nothing of them was put in place."""

    def __init__(self, path: Path, exc: OSError) -> None:
        self.path = path
        reason = exc.strerror or str(exc)
        super().__init__(f"cannot write the outputs to {path}: {reason}")


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux renameat2); False where the call is not available."""
    libc_name = ctypes.util.find_library("c")
    if libc_name is None:
        return False
    libc = ctypes.CDLL(libc_name, use_errno=True)
    renameat2 = getattr(libc, "renameat2", None)
    if renameat2 is None:
        return False
    at_fdcwd = -100
    rc = renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), _RENAME_EXCHANGE)
    if rc == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL):  # no such call, or a file system without it
        return False
    raise OSError(err, os.strerror(err), str(b))


def _sweep_stale(final: Path) -> None:
    """Staging folders of ``final`` left by killed processes."""
    prefix = _STAGE.format(name=final.name)
    with contextlib.suppress(OSError):
        for p in final.parent.iterdir():
            if p.name.startswith(prefix) and p.is_dir():
                pid = p.name[len(prefix) :].split("-", 1)[0]
                if not (pid.isdigit() and process_alive(int(pid))):
                    shutil.rmtree(p, ignore_errors=True)


def process_alive(pid: int) -> bool:
    """A process ``pid`` runs (this one included): the owner of a staging or checkpoint
    folder."""
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def stage(final: Path) -> Path:
    """A new, empty staging folder for ``final`` (beside it, on the same file system), its
    parent created. A destination that cannot be written is bad input: :class:`InputError`
    naming it, before anything runs."""
    final = Path(final)
    if final.exists() and not final.is_dir():
        raise InputError(f"{final}: exists and is not a folder (the output folder goes there)")
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
        _sweep_stale(final)
        path = final.parent / (
            _STAGE.format(name=final.name) + f"{os.getpid()}-{uuid.uuid4().hex[:8]}"
        )
        path.mkdir()
    except OSError as exc:
        raise InputError(f"{final}: cannot write there ({exc.strerror or exc})") from None
    return path


def commit(staged: Path, final: Path) -> None:
    """Put the complete ``staged`` folder at ``final`` in one step (see the module), and
    remove what was there. Files are flushed to disk first, so that a crash after the swap
    cannot leave them empty."""
    for root, _dirs, files in os.walk(staged):
        for name in files:
            with open(os.path.join(root, name), "rb+") as fh:
                os.fsync(fh.fileno())
    if not final.exists():
        os.rename(staged, final)
        return
    if _exchange(staged, final):
        shutil.rmtree(staged, ignore_errors=True)  # it now holds the old result
        return
    old = final.parent / (_STAGE.format(name=final.name) + f"{os.getpid()}-old")
    os.rename(final, old)
    os.rename(staged, final)
    shutil.rmtree(old, ignore_errors=True)


@contextlib.contextmanager
def output_folder(final: Path) -> Iterator[Path]:
    """Write into the staging folder this yields; on a clean exit it becomes ``final`` at
    once. An :class:`OSError` while writing (a full disk) removes the staging folder, leaves
    ``final`` as it was and raises :class:`OutputError` (exit 1)."""
    final = Path(final)
    staged = stage(final)
    try:
        yield staged
        commit(staged, final)
    except OSError as exc:
        shutil.rmtree(staged, ignore_errors=True)
        raise OutputError(final, exc) from None
    except BaseException:
        shutil.rmtree(staged, ignore_errors=True)
        raise


def replace_file(final: Path, write: Callable[[Path], object]) -> Path:
    """Write one file through a temporary sibling and ``os.replace``: ``write(tmp_path)``
    writes it; a reader never sees it half written."""
    final = Path(final)
    if final.is_dir():
        raise InputError(f"{final}: is a folder (a file goes there)")
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{final}: cannot write there ({exc.strerror or exc})") from None
    tmp = final.parent / f".{final.name}.partial-{os.getpid()}-{uuid.uuid4().hex[:8]}{final.suffix}"
    try:
        write(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, final)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise OutputError(final, exc) from None
    return final
