"""Output folders that ddarm owns, written whole or not at all (issues 13 and 25).

**Ownership.** Every folder ddarm writes into carries a manifest, ``.ddarm-manifest.json``,
listing the files ddarm wrote there (relative paths). ddarm deletes and overwrites only the
files its manifest lists:

- a folder that does not exist, or is empty, is ddarm's to create;
- a folder with a manifest is ddarm's to write into; what else is in it (a user's notes, a
  subfolder) is left as it is;
- a folder that holds files and no manifest is refused (:class:`ForeignFolderError`, exit 2)
  unless ``force``: then ddarm writes its files beside the others and replaces or deletes
  none of them;
- a file of a name ddarm writes that ddarm did not write is never replaced, ``force`` or not
  (:class:`ClashError`, :class:`ForeignFileError`): the user renames it or writes elsewhere;
- a single file (``--rrd elsewhere.rrd``, a sweep's figure) may be created anywhere, and
  replaces an existing file only where that folder's manifest lists it.

**Atomicity.** A result is written into a hidden staging folder beside its destination, then
put in place:

- where the destination does not exist, by renaming the staging folder;
- where it is a folder ddarm made itself (its manifest says ``created``) and holds nothing
  but ddarm's files (the usual case: ``out/NAME``), by
  exchanging the two folders in one step (Linux ``renameat2`` with ``RENAME_EXCHANGE``), the
  folder's permissions carried over: a ``kill -9`` at any instant leaves the previous complete
  result or the new one, never a mix;
- otherwise (it also holds a user's files; the user made it; it is a link, or the current
  folder), file by file, each with ``os.replace`` (never a truncated file), so that the folder
  itself stays as it is; the manifest says ``"state": "writing"`` until the last file is in
  place, so that a kill part-way is seen as such by readers (:func:`check_complete`) and
  repaired by the next write.

In ``merge`` mode (reproduce, analyze, identify, map: folders that collect outputs over
several commands) the new files join those already there; otherwise they replace ddarm's
earlier files.

Staging folders and temporary files left by a killed process are removed by the next command
that writes into the same folder, and listed by ``ddarm list --stale``.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import errno
import json
import os
import re
import shutil
import stat
import uuid
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ddarm.errors import InputError, RunFailedError

MANIFEST = ".ddarm-manifest.json"
#: What a run's folder holds (top level), besides a recording.
RUN_FILES = ("run.npz", "summary.json", "plots")
_MANIFEST_FORMAT = 1
_STAGE = ".{name}.partial-"
_STAGE_MARK = ".ddarm-staging"  # inside every staging folder: only such folders are swept
# a staging folder or temporary file: .NAME.partial-PID-HEX[.ext]
_PARTIAL = re.compile(r"^\.(?P<name>.+)\.partial-(?P<pid>\d+)-(?P<tag>[0-9a-f]{8}|old)(\.\w+)?$")
_RENAME_EXCHANGE = 2  # linux/fs.h


class OutputError(RunFailedError):
    """The outputs could not be written (a full disk, a folder that became unwritable): exit
    code 1; nothing of them was put in place."""

    def __init__(self, path: Path, exc: OSError) -> None:
        self.path = path
        reason = exc.strerror or str(exc)
        super().__init__(f"cannot write the outputs to {path}: {reason}")


class ForeignFolderError(InputError):
    """A folder ddarm would write into holds files it did not write (exit 2)."""

    def __init__(self, folder: Path, names: list[str]) -> None:
        self.folder = folder
        self.names = names
        shown = _shown(names)
        super().__init__(
            f"{folder}: holds files that ddarm did not write ({shown}); ddarm never deletes or "
            "overwrites them. Choose a new or empty output folder (--out; out= in the API), or "
            "write ddarm's files beside them with --force (force=True): nothing of theirs is "
            "replaced or deleted"
        )


class ForeignFileError(InputError):
    """A file ddarm would write exists, and ddarm did not write it (exit 2, even with
    ``--force``: ddarm never overwrites what is not its own)."""

    def __init__(self, path: Path, option: str | None = None) -> None:
        self.path = path
        where = f" {option}" if option else ""
        super().__init__(
            f"{path}: exists, and ddarm did not write it; ddarm never overwrites it. Rename or "
            f"remove it, or choose another{where or ' output'} path"
        )


class ClashError(InputError):
    """Files of names ddarm writes exist in a folder, and ddarm did not write them (exit 2,
    even with ``--force``)."""

    def __init__(self, folder: Path, names: list[str]) -> None:
        self.folder = folder
        self.names = names
        super().__init__(
            f"{folder}: already holds {_shown(names)}, of the names ddarm writes, and ddarm did "
            "not write them; ddarm never overwrites them, --force or not. Rename or remove them, "
            "or choose another output folder (--out; out= in the API)"
        )


def _shown(names: list[str]) -> str:
    top = list(dict.fromkeys(n.split("/", 1)[0] + ("/" if "/" in n else "") for n in names))
    return ", ".join(top[:5]) + (f" and {len(top) - 5} more" if len(top) > 5 else "")


# --- the manifest ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Manifest:
    """What a folder's manifest says: the files ddarm wrote there, and whether the last write
    finished (``state`` ``"complete"``) or was interrupted part-way (``"writing"``)."""

    files: frozenset[str]
    state: str = "complete"
    created: bool = False  # ddarm made the folder itself (it may swap it whole)


def read_manifest(folder: Path) -> Manifest | None:
    """The manifest of ``folder``; None where it has none. A damaged manifest is
    :class:`InputError` naming it (ddarm can no longer tell its files from a user's)."""
    path = Path(folder) / MANIFEST
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        files = data["files"]
        state = data.get("state", "complete")
        if (
            not isinstance(files, list)
            or not all(isinstance(f, str) and _safe_relative(f) for f in files)
            or state not in ("complete", "writing")
        ):
            raise ValueError("expected files: a list of relative paths, state: complete|writing")
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise InputError(
            f"{path}: ddarm's list of the files it wrote there is damaged ({exc}); ddarm "
            "cannot tell its files from others there: remove that file, or write elsewhere"
        ) from None
    return Manifest(frozenset(files), state, data.get("created") is True)


def _safe_relative(name: str) -> bool:
    p = Path(name)
    return bool(name) and not p.is_absolute() and ".." not in p.parts and name != MANIFEST


def _write_manifest(
    folder: Path, files: Iterable[str], state: str = "complete", created: bool = False
) -> None:
    data = {
        "format": _MANIFEST_FORMAT,
        "written_by": "ddarm",
        "state": state,
        "created": created,
        "files": sorted(set(files)),
    }
    tmp = folder / f".{MANIFEST}.partial-{os.getpid()}-{uuid.uuid4().hex[:8]}"
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(json.dumps(data, indent=1) + "\n")
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, folder / MANIFEST)


def check_complete(folder: Path) -> None:
    """:class:`InputError` where ``folder``'s last write was interrupted part-way (its files
    may be a mix of two results)."""
    m = read_manifest(Path(folder))
    if m is not None and m.state != "complete":
        raise InputError(
            f"{folder}: ddarm was stopped while writing this folder, so its files may mix two "
            "results; run the command that wrote it again"
        )


def _entries(folder: Path) -> list[str]:
    """Every file (and empty folder) under ``folder``, relative, but the manifest and ddarm's
    leftovers of killed processes."""
    out: list[str] = []
    for root, dirs, files in os.walk(folder):
        rel = Path(root).relative_to(folder)
        dirs[:] = [d for d in dirs if not _is_partial(d)]
        for name in files:
            if rel == Path(".") and (name == MANIFEST or _is_partial(name)):
                continue
            out.append(str(rel / name) if rel != Path(".") else name)
        if not files and not dirs and rel != Path("."):
            out.append(str(rel) + "/")
    return sorted(out)


def _is_partial(name: str) -> bool:
    return _PARTIAL.match(name) is not None


def foreign_entries(folder: Path) -> list[str]:
    """The entries of an existing ``folder`` that ddarm did not write (none where it does not
    exist)."""
    folder = Path(folder)
    if not folder.is_dir():
        return []
    m = read_manifest(folder)
    owned = m.files if m is not None else frozenset()
    return [e for e in _entries(folder) if e not in owned]


def claim(folder: Path, force: bool = False, names: Iterable[str] = ()) -> None:
    """Check, before anything runs, that ddarm may write its outputs into ``folder`` (see the
    module): :class:`ForeignFolderError` where it holds files and no manifest, unless
    ``force``; :class:`ClashError` where a file of one of ``names`` (what ddarm will write
    there, top level) is there and not ddarm's, force or not (the files it writes inside a
    folder are checked as they are put in place, :func:`commit`); :class:`InputError` where
    it is a file."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise InputError(f"{folder}: exists and is not a folder (the output folder goes there)")
    if not folder.is_dir():
        return
    m = read_manifest(folder)  # a damaged one is refused, force or not
    if m is None and not force:
        entries = _entries(folder)
        if entries:
            raise ForeignFolderError(folder, entries)
    foreign = set(foreign_entries(folder))
    clash = sorted(foreign & set(names))  # a user's file inside ddarm's plots/ may stay there
    if clash:
        raise ClashError(folder, clash)


# --- staging and committing -----------------------------------------------------------------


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


@dataclass(frozen=True)
class Leftover:
    """A staging folder or temporary file that a killed ddarm process left."""

    path: Path
    pid: int
    size_bytes: int


def stale(parent: Path) -> list[Leftover]:
    """The leftovers of killed ddarm processes directly in ``parent``: staging folders that
    carry ddarm's mark or manifest (or are empty), and temporary files, whose process is
    gone."""
    out: list[Leftover] = []
    with contextlib.suppress(OSError):
        for p in Path(parent).iterdir():
            m = _PARTIAL.match(p.name)
            if m is None or process_alive(int(m.group("pid"))):
                continue
            if p.is_dir() and not p.is_symlink():
                ours = (p / _STAGE_MARK).is_file() or (p / MANIFEST).is_file()
                if not ours and any(p.iterdir()):
                    continue  # not a folder ddarm staged (an empty one is harmless to remove)
                size = sum(f.stat().st_size for f in p.rglob("*") if f.is_file())
            elif p.is_file() and not p.is_symlink():
                size = p.stat().st_size
            else:
                continue
            out.append(Leftover(p, int(m.group("pid")), size))
    return sorted(out, key=lambda x: x.path.name)


def sweep_stale(parent: Path) -> list[Leftover]:
    """Remove the leftovers of killed processes in ``parent`` (:func:`stale`); return them."""
    gone = stale(parent)
    for x in gone:
        if x.path.is_dir():
            shutil.rmtree(x.path, ignore_errors=True)
        else:
            with contextlib.suppress(OSError):
                x.path.unlink()
    return gone


def stage(final: Path, force: bool = False, names: Iterable[str] = ()) -> Path:
    """A new, empty staging folder for ``final`` (beside it, on the same file system), its
    parent created, after :func:`claim` (``names``: what will be written there). A destination
    that cannot be written is bad input: :class:`InputError` naming it, before anything
    runs."""
    final = Path(final)
    claim(final, force, names)
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
        sweep_stale(final.parent)
        path = final.parent / (
            _STAGE.format(name=final.name) + f"{os.getpid()}-{uuid.uuid4().hex[:8]}"
        )
        path.mkdir()
        (path / _STAGE_MARK).touch()
    except OSError as exc:
        raise InputError(f"{final}: cannot write there ({exc.strerror or exc})") from None
    return path


def _staged_files(staged: Path) -> list[str]:
    return [e for e in _entries(staged) if e != _STAGE_MARK and not e.endswith("/")]


def _fsync_all(staged: Path, files: list[str]) -> None:
    for name in files:
        with open(staged / name, "rb+") as fh:
            os.fsync(fh.fileno())


def _remove_files(folder: Path, files: Iterable[str]) -> None:
    """Remove ``files`` (relative) from ``folder`` and then the folders they leave empty."""
    parents: set[Path] = set()
    for name in files:
        p = folder / name
        with contextlib.suppress(FileNotFoundError, IsADirectoryError, NotADirectoryError):
            p.unlink()
        parents.update(q for q in p.parents if q != folder and folder in q.parents)
    for d in sorted(parents, key=lambda q: len(q.parts), reverse=True):
        with contextlib.suppress(OSError):
            d.rmdir()  # only an empty one goes


def commit(staged: Path, final: Path, force: bool = False, merge: bool = False) -> Path:
    """Put the complete ``staged`` folder's files at ``final`` (see the module) and remove
    the staging folder; return ``final``. Files are flushed to disk first, so that a crash
    after the swap cannot leave them empty."""
    staged, final = Path(staged), Path(final)
    new = _staged_files(staged)
    _fsync_all(staged, new)
    if not final.exists():
        _write_manifest(staged, new, created=True)  # from here it marks the folder as ddarm's
        (staged / _STAGE_MARK).unlink()
        os.rename(staged, final)
        return final
    old = read_manifest(final)
    owned = old.files if old is not None else frozenset()
    present = _entries(final)
    foreign = [e for e in present if e not in owned]
    clash = sorted(set(new) & set(foreign))
    if clash:
        raise ClashError(final, clash)
    if not foreign and not merge and old is not None and old.created and _exchangeable(final):
        _write_manifest(staged, new, created=True)
        (staged / _STAGE_MARK).unlink()
        with contextlib.suppress(OSError):  # the folder's permissions go with it
            os.chmod(staged, stat.S_IMODE(final.stat().st_mode))
        if _exchange(staged, final):
            _settle_old(staged, final, owned)
            return final
        (staged / _STAGE_MARK).touch()
    keep = set(owned) if merge else set()
    created = old is not None and old.created
    _write_manifest(final, set(owned) | set(new), "writing", created)
    for name in new:
        (final / name).parent.mkdir(parents=True, exist_ok=True)
        os.replace(staged / name, final / name)
    _remove_files(final, set(owned) - set(new) - keep)
    _write_manifest(final, set(new) | keep, created=created)
    shutil.rmtree(staged, ignore_errors=True)
    return final


def _exchangeable(final: Path) -> bool:
    """``final`` may be swapped whole for its staging folder: a real folder (not a link, whose
    target would be left behind) that is not the current folder or one above it (a shell sitting
    in it would be left in a deleted folder)."""
    if final.is_symlink():
        return False
    try:
        here = Path.cwd().resolve()
    except OSError:
        return False
    there = final.resolve()
    return here != there and there not in here.parents


def _settle_old(old_dir: Path, final: Path, owned: frozenset[str]) -> None:
    """After an exchange ``old_dir`` holds the earlier result: remove ddarm's files from it;
    anything else (a file a user put there a moment before the swap) goes back to ``final``.
    Its manifest goes last: until then, a kill leaves a folder that :func:`stale` knows as
    ddarm's."""
    _remove_files(old_dir, owned)
    for p in list(old_dir.iterdir()) if old_dir.is_dir() else []:
        target = final / p.name
        if p.name != MANIFEST and not target.exists():
            os.rename(p, target)
    with contextlib.suppress(FileNotFoundError):
        (old_dir / MANIFEST).unlink()
    with contextlib.suppress(OSError):
        old_dir.rmdir()
    if old_dir.exists():  # a name taken on both sides: keep it, marked for a person to look
        os.rename(old_dir, final.parent / f".{final.name}.kept-{uuid.uuid4().hex[:8]}")


def discard(staged: Path) -> None:
    """Remove a staging folder (nothing of it is put in place)."""
    shutil.rmtree(staged, ignore_errors=True)


@contextlib.contextmanager
def output_folder(
    final: Path, force: bool = False, merge: bool = False, names: Iterable[str] = ()
) -> Iterator[Path]:
    """Write into the staging folder this yields; on a clean exit its files are put at
    ``final`` (:func:`commit`). An :class:`OSError` while writing (a full disk) removes the
    staging folder, leaves ``final`` as it was and raises :class:`OutputError` (exit 1)."""
    final = Path(final)
    staged = stage(final, force, names)
    with filling(staged, final, force, merge):
        yield staged


@contextlib.contextmanager
def filling(staged: Path, final: Path, force: bool = False, merge: bool = False) -> Iterator[None]:
    """The block writes into ``staged`` (from :func:`stage`); on a clean exit its files are put
    at ``final`` (:func:`commit`). Any exception removes the staging folder and leaves ``final``
    as it was; an :class:`OSError` (a full disk) is raised as :class:`OutputError` (exit 1)."""
    try:
        yield
        commit(staged, final, force, merge)
    except OSError as exc:
        discard(staged)
        raise OutputError(final, exc) from None
    except BaseException:
        discard(staged)
        raise


def holds_complete_result(folder: Path) -> bool:
    """``folder`` is ddarm's and holds a run that completed (summary status ok)."""
    folder = Path(folder)
    try:
        m = read_manifest(folder)
    except InputError:
        return False
    if m is None or m.state != "complete" or "summary.json" not in m.files:
        return False
    try:
        summary: Any = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(summary, dict) and summary.get("status") == "ok"


def failed_folder(final: Path, force: bool = False) -> Path:
    """Where a failed or interrupted run goes when ``final`` holds a complete result, so that
    it never replaces it: ``NAME.failed`` beside it (``NAME.failed-2``, … where that is a
    folder ddarm may not write)."""
    final = Path(final)
    for i in range(1, 100):
        cand = final.parent / (f"{final.name}.failed" + (f"-{i}" if i > 1 else ""))
        try:
            claim(cand, force, RUN_FILES)
        except InputError:
            continue
        return cand
    raise InputError(f"{final}: no free NAME.failed folder beside it for the failed run")


# --- single files ---------------------------------------------------------------------------


def claim_file(final: Path, option: str | None = None) -> None:
    """Check, before anything runs, that ddarm may write the file ``final``: it is not a folder
    and, where it exists, ddarm wrote it (its folder's manifest lists it):
    :class:`ForeignFileError` otherwise, naming ``option`` (the command-line option that
    named the file) in its advice."""
    final = Path(final)
    if final.is_dir():
        raise InputError(f"{final}: is a folder (a file goes there)")
    if final.exists() and not owns_file(final):
        raise ForeignFileError(final, option)


def replace_file(final: Path, write: Callable[[Path], object], option: str | None = None) -> Path:
    """Write one file through a temporary sibling and ``os.replace``, and list it in its
    folder's manifest: ``write(tmp_path)`` writes it; a reader never sees it half written. An
    existing file that ddarm did not write there is never replaced (:class:`ForeignFileError`,
    its advice naming ``option``)."""
    final = Path(final)
    if final.is_dir():
        raise InputError(f"{final}: is a folder (a file goes there)")
    folder = final.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{final}: cannot write there ({exc.strerror or exc})") from None
    claim_file(final, option)
    sweep_stale(folder)
    tmp = folder / f".{final.name}.partial-{os.getpid()}-{uuid.uuid4().hex[:8]}{final.suffix}"
    try:
        write(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, final)
        m = read_manifest(folder)  # again: another writer may have added to it meanwhile
        files = (m.files if m is not None else frozenset()) | {final.name}
        _write_manifest(folder, files, created=m is not None and m.created)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise OutputError(final, exc) from None
    return final


def own_file(path: Path) -> None:
    """List ``path`` in its folder's manifest (a file ddarm creates and appends to itself,
    such as a sweep's rows)."""
    path = Path(path)
    m = read_manifest(path.parent)
    files = m.files if m is not None else frozenset()
    if path.name not in files:
        _write_manifest(path.parent, files | {path.name}, created=m is not None and m.created)


def owns_file(path: Path) -> bool:
    """``path`` is listed in its folder's manifest."""
    path = Path(path)
    m = read_manifest(path.parent)
    return m is not None and path.name in m.files
