"""Atomic outputs: every file trackride writes appears whole or not at all.

Two guarantees, against a process killed at any instant (SIGKILL, a crash, Ctrl-C):

* **one file** (:func:`atomic_write_text`, :func:`atomic_write_bytes`, :func:`atomic_path`,
  :func:`write_table`): the content goes to a temporary file in the same folder, is
  flushed and ``fsync``-ed, and is renamed over the target with ``os.replace`` (atomic on
  POSIX and Windows within one filesystem). A reader sees the old file or the new one,
  never a truncated one.
* **one folder** (:func:`replace_folder`): the files of a run are written into a fresh
  temporary sibling folder, which then takes the place of the output folder in one step,
  so the folder always holds one complete run (the old one or the new one), never a mix.
  On Linux the step is ``renameat2(..., RENAME_EXCHANGE)`` (kernel >= 3.15, glibc >= 2.28,
  called through ctypes), which swaps the two folders atomically; the old run, now at
  the temporary name, is removed after. Where that call is missing or the filesystem
  refuses it, the fallback is two renames (old folder aside, new folder in): each is
  atomic, but between them the output folder is briefly absent, and a kill exactly
  there leaves the old complete run in the ``.<name>.trackride-old-*`` sibling.

Files in the output folder that the new run does not write (another program's files, a
figure written later, a sweep's journal) are kept: before the swap they are hard-linked
into the new folder (so they never disappear), and whatever is still only in the old
folder after the swap (a file created meanwhile, a subfolder, a filesystem without hard
links) is moved across; only names the new run writes, or lists in ``owned``, are
replaced or dropped. Temporary files and folders carry the writer's process id; those of
a killed writer are removed by the next write of the same file or folder once that
process no longer exists.

:func:`check_output_dir` checks an output location before any computation, so a bad
``--out`` fails at once with a one-line :class:`~trackride.errors.ParameterError`.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import errno
import os
import re
import secrets
import shutil
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path

from .errors import ParameterError

__all__ = ["atomic_write_text", "atomic_write_bytes", "atomic_path", "write_table", "replace_folder", "check_output_dir",
           "read_toml_table", "resolve_path"]

_AT_FDCWD = -100
_RENAME_EXCHANGE = 2
#: Names of temporary siblings: ``.<name>.trackride-<new|old|tmp>-<pid>-<token>`` (folders: new, old; files: tmp).
_SIBLING = re.compile(r"^\.(?P<name>.+)\.trackride-(?:new|old|tmp)-(?P<pid>\d+)-[0-9A-Za-z_]+(?:\.[^.]*)?$")


def _umask() -> int:
    """The process umask, read without changing it where /proc allows (thread-safe)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _fsync_dir(folder: Path) -> None:
    """Make a rename inside ``folder`` durable (no-op where folders cannot be opened, e.g. Windows)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path):
    """Context manager: a temporary path beside ``path`` to write; renamed onto ``path`` on success.

    For writers that want a file name (pandas, matplotlib's ``savefig``). On an exception the
    temporary file is removed and ``path`` is untouched. The new file gets the mode a plain
    ``open(path, "w")`` would give it.
    """
    target = Path(path)
    folder = target.parent
    folder.mkdir(parents=True, exist_ok=True)
    _remove_stale_siblings(target)
    # the temporary name ends in the target's suffix: writers such as savefig pick the format by it
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{target.name}.trackride-tmp-{os.getpid()}-", suffix=target.suffix)
    os.close(fd)
    tmp = Path(tmp)
    try:
        yield tmp
        with open(tmp, "rb+") as fh:  # the writer may have closed it without fsync
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    _fsync_dir(folder)


def atomic_write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file in the same folder, fsync, os.replace)."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)
    return Path(path)


def atomic_write_text(path, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically, encoded as ``encoding`` (default UTF-8)."""
    return atomic_write_bytes(path, text.encode(encoding))


def write_table(frame, path, *, index: bool = False) -> Path:
    """Write a table atomically with pandas: ``.csv``, ``.parquet`` or ``.md`` by the suffix of ``path``.

    ``frame`` is a ``pandas.DataFrame`` or anything ``pandas.DataFrame`` accepts (a list of
    row dicts, a dict of columns).
    """
    import pandas as pd

    target = Path(path)
    df = frame if isinstance(frame, pd.DataFrame) else pd.DataFrame(frame)
    suffix = target.suffix.lower()
    if suffix not in (".csv", ".parquet", ".md"):
        raise ParameterError(f"table path = {str(path)!r}: suffix {target.suffix!r}; allowed .csv, .parquet, .md")
    with atomic_path(target) as tmp:
        if suffix == ".csv":
            df.to_csv(tmp, index=index)
        elif suffix == ".parquet":
            df.to_parquet(tmp, index=index)
        else:
            tmp.write_text(df.to_markdown(index=index) + "\n", encoding="utf-8")
    return target


def _renameat2_exchange():
    """``renameat2`` of the C library, or None where it is missing (not Linux, glibc < 2.28)."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return None
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    fn.restype = ctypes.c_int
    return fn


_EXCHANGE = _renameat2_exchange()


def _exchange(a: Path, b: Path) -> bool:
    """Swap two existing paths atomically; False where the system or filesystem cannot."""
    if _EXCHANGE is None:
        return False
    if _EXCHANGE(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP, errno.EOPNOTSUPP, errno.EXDEV):
        return False  # kernel or filesystem without RENAME_EXCHANGE
    raise OSError(err, f"renameat2({str(a)!r}, {str(b)!r}, RENAME_EXCHANGE): {os.strerror(err)}")


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # exists, owned by someone else
        return True
    return True


def _remove_stale_siblings(out: Path) -> None:
    """Remove temporary siblings of ``out`` (file or folder) left by writers that were killed (their pid is gone)."""
    try:
        entries = list(out.parent.iterdir())
    except OSError:
        return
    for entry in entries:
        m = _SIBLING.match(entry.name)
        if m and m["name"] == out.name and not _pid_alive(int(m["pid"])):
            if entry.is_dir() and not entry.is_symlink():
                shutil.rmtree(entry, ignore_errors=True)
            else:
                with contextlib.suppress(OSError):
                    entry.unlink()


def _fsync_tree(folder: Path) -> None:
    for root, _dirs, files in os.walk(folder):
        for name in files:
            p = os.path.join(root, name)
            if os.path.islink(p):
                continue
            with open(p, "rb") as fh:
                os.fsync(fh.fileno())
        _fsync_dir(Path(root))


def _carry_foreign(old: Path, new: Path, keep: Callable[[str], bool], *, link: bool) -> None:
    """Bring entries of ``old`` that ``new`` lacks into ``new``: hard links (``link``) or moves."""
    try:
        entries = list(old.iterdir())
    except FileNotFoundError:
        return
    for entry in entries:
        dest = new / entry.name
        if not keep(entry.name) or os.path.lexists(dest):
            continue
        if link:
            if entry.is_file() and not entry.is_symlink():
                with contextlib.suppress(OSError):  # no hard links here: moved after the swap instead
                    os.link(entry, dest)
        else:
            with contextlib.suppress(FileNotFoundError):
                os.rename(entry, dest)


def replace_folder(out_dir, write: Callable[[Path], None], *, owned: Iterable[str] = ()) -> Path:
    """Replace the run in ``out_dir`` by the files ``write(folder)`` puts into ``folder``, all together.

    ``write`` receives a fresh empty temporary folder beside ``out_dir`` (same filesystem)
    and fills it with the new run. If it raises, the temporary folder is removed and
    ``out_dir`` is untouched. Otherwise every file is fsync-ed and the temporary folder
    takes the place of ``out_dir`` atomically (see the module docstring for the mechanism
    and its fallback). ``out_dir`` is created if missing; a symbolic link to a folder is
    followed (the target folder is replaced, the link kept). If this process's working
    folder is ``out_dir`` or inside it, the process moves into the new folder with it
    (other processes working there keep the old, removed one, as with any folder swap).

    Entries of the old folder that ``write`` did not create are kept, except the names in
    ``owned``, which belong to a run: a run that no longer writes one of them drops the
    old one instead of keeping it beside the new run. Returns ``Path(out_dir)``.
    """
    given = Path(out_dir)
    out = Path(os.path.realpath(given))
    parent = out.parent
    parent.mkdir(parents=True, exist_ok=True)
    if out.exists() and not out.is_dir():
        raise ParameterError(f"out = {str(given)!r}: is a file; the output folder must be a directory")
    _remove_stale_siblings(out)
    try:
        cwd = os.getcwd()
    except OSError:
        cwd = None
    if cwd is not None and os.path.commonpath([cwd, str(out)]) != str(out):
        cwd = None  # the working folder is not inside the one replaced
    token = f"{os.getpid()}-{secrets.token_hex(4)}"
    new = parent / f".{out.name}.trackride-new-{token}"
    new.mkdir()
    try:
        write(new)
        written = {p.name for p in new.iterdir()}
        dropped = set(owned) | written

        def keep(name: str) -> bool:
            return name not in dropped

        mode = (out.stat().st_mode & 0o7777) if out.is_dir() else (0o777 & ~_umask())
        os.chmod(new, mode)
        _fsync_tree(new)
        _carry_foreign(out, new, keep, link=True)
        if not out.exists():
            try:
                os.rename(new, out)  # first run: nothing to swap with
                _fsync_dir(parent)
                return given
            except OSError as exc:
                if exc.errno not in (errno.EEXIST, errno.ENOTEMPTY):
                    raise  # else a concurrent writer created it: swap with theirs below
        if _exchange(new, out):
            old = new  # the old run now sits at the temporary name
        else:
            old = parent / f".{out.name}.trackride-old-{token}"
            os.rename(out, old)
            try:
                os.rename(new, out)
            except OSError:
                os.rename(old, out)  # put the old run back rather than leave no folder
                raise
        _fsync_dir(parent)
    except BaseException:
        shutil.rmtree(new, ignore_errors=True)
        raise
    _carry_foreign(old, out, keep, link=False)  # created meanwhile, subfolders, no hard links
    if cwd is not None:  # this process worked inside the old folder: follow the swap into the new one
        with contextlib.suppress(OSError):
            os.chdir(cwd)
    shutil.rmtree(old, ignore_errors=True)
    return given


def check_output_dir(path, name: str = "out") -> Path:
    """Check, before any computation, that ``path`` can become an output folder; returns ``Path(path)``.

    Raises a one-line :class:`~trackride.errors.ParameterError` (naming ``name``, e.g. the
    CLI's ``--out``) when ``path`` is a file, lies below a file, or its nearest existing
    folder is not writable (permissions, a read-only filesystem). Creates nothing that
    stays: writability is probed with a temporary file, removed at once.
    """
    if not isinstance(path, (str, os.PathLike)) or str(path) == "":
        raise ParameterError(f"{name} = {path!r}: must be a folder path")
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ParameterError(f"{name} = {str(path)!r}: is a file; the output folder must be a directory")
    probe = p
    for _ in range(len(p.absolute().parts) + 1):  # bounded: one step per path component
        if probe.exists():
            break
        probe = probe.parent
    if not probe.is_dir():
        raise ParameterError(f"{name} = {str(path)!r}: {str(probe)!r} is a file, so no folder can be made below it")
    try:
        with tempfile.TemporaryFile(dir=probe):
            pass
    except OSError as exc:
        why = "is on a read-only filesystem" if exc.errno == errno.EROFS else f"is not writable ({exc.strerror})"
        raise ParameterError(f"{name} = {str(path)!r}: {str(probe)!r} {why}") from None
    return p


def read_toml_table(path, table: str, name: str) -> tuple[dict, Path]:
    """The ``[table]`` of a UTF-8 TOML file that holds that one table, and the file's path.

    ``name`` is what the file is called in the error for a missing file (its parameter name);
    every failure is a one-line :class:`~trackride.errors.ParameterError` naming the file.
    """
    import tomllib

    from .errors import ParameterError

    p = Path(path)
    if not p.is_file():
        raise ParameterError(f"{name} = {str(path)!r}: no such file", key=name, value=str(path))
    try:
        doc = tomllib.loads(p.read_bytes().decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise ParameterError(f"{p}: not UTF-8 text (byte {exc.start}); a {table} file is UTF-8 TOML") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{p}: not valid TOML ({str(exc).splitlines()[0]})") from None
    if set(doc) != {table} or not isinstance(doc[table], dict):
        raise ParameterError(f"{p}: expected exactly one [{table}] table, found {sorted(doc)}")
    return doc[table], p


def resolve_path(name, base_dir, names=()):
    """A path written inside an input file, resolved against the folder ``base_dir`` of that file.

    The one rule of every trackride input file (docs/formats.md, "Paths inside files"): a
    relative path is relative to the file that names it, never to the working directory.
    A file there wins; otherwise a name in ``names`` (a preset or shipped profile) stays as
    it is; anything else becomes ``base_dir / name``, so the loader's "no such file" error
    names the place it looked. Absolute paths, non-text values and ``base_dir=None`` (a
    table built in a script, which has no file) are returned unchanged.
    """
    if base_dir is None or not isinstance(name, (str, os.PathLike)) or str(name) == "":
        return name
    text = str(name)
    if Path(text).is_absolute():
        return text
    candidate = Path(base_dir) / text
    if candidate.is_file() or text not in names:
        return str(candidate)
    return text
