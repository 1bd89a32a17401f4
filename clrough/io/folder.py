"""Folders written whole or not at all, and proven clrough's before they are replaced.

A folder of files (a run, a set of figures) is written into a sibling temporary folder
(:func:`write_folder`, :func:`new_folder`), with ``manifest.json`` (clrough's format: the
SHA-256 of every file) last, then swapped in for the old folder. A crash at any point leaves
the old folder, the new one, or none; never a mix. An existing folder is replaced only if
clrough can prove it wrote it (:func:`owned_files`: every entry listed in its manifest,
unchanged), and of it only the listed files are removed. Readers check every file they use
against the manifest (:func:`verify_folder`).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import secrets
import stat
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ParameterError
from .atomic import WriteError, check_output_path, fsync_folder, json_bytes, write_bytes
from .read import open_regular, read_json

MANIFEST = "manifest.json"
MANIFEST_FORMAT = "clrough run folder"
MANIFEST_SCHEMA = 1
STORE_MARKER = "campaign.json"  # a campaign store's marker (clrough.store.CAMPAIGN)


def check_replaceable(path: str | Path, name: str = "out", needed_bytes: int = 0) -> Path:
    """``path`` as a Path if a folder written whole (:func:`write_folder`,
    :func:`new_folder`) may take its place, else a ParameterError naming ``name``: a path
    :func:`check_output_path` accepts, not a symbolic link, not the current folder or one
    above it, not inside a run folder or store (:func:`check_outside_outputs`), and new,
    empty, or a folder clrough wrote, unchanged (:func:`owned_files`)."""
    path = check_output_path(path, name, needed_bytes)
    if path.is_symlink():
        raise ParameterError(name, "a folder path that is not a symbolic link", str(path))
    here = Path.cwd()
    if path.resolve() in (here, *here.parents):
        raise ParameterError(
            name, "a folder path other than the current folder or one above it", str(path)
        )
    check_outside_outputs(path, name)
    if path.exists() and any(path.iterdir()):
        owned_files(path, name)
    return path


def check_apart(out: str | Path, inputs: Mapping[str, str | Path], name: str = "out") -> Path:
    """``out`` as a Path unless it is one of ``inputs`` ({what: path}, the paths a command
    reads), a folder holding one, or a path inside one: a ParameterError naming ``name``,
    since writing it would replace or change what is read."""
    out = Path(out)
    mine = [out.resolve(), *out.resolve().parents]
    for what, given in inputs.items():
        source = Path(given).resolve()
        theirs = [source, *source.parents]
        if any(_same(p, source) for p in mine) or any(_same(p, mine[0]) for p in theirs):
            raise ParameterError(
                name,
                f"a path apart from the input {what} ({given}): not it, "
                "a folder holding it, nor a path inside it",
                str(out),
            )
    return out


def _same(a: Path, b: Path) -> bool:
    """Whether resolved paths ``a`` and ``b`` name one file (also through a bind mount)."""
    if a == b:
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:  # one of them does not exist: then the resolved names decide
        return False


def check_outside_outputs(path: str | Path, name: str = "out") -> Path:
    """``path`` as a Path unless a folder above it is a run folder clrough wrote (a
    ``manifest.json`` of clrough's) or a campaign store (``draws/`` and ``campaign.json``:
    either alone may be a user's): a ParameterError naming ``name``,
    since a file of someone else's inside one makes it a folder clrough may no longer
    replace."""
    path = Path(path)
    for folder in path.resolve().parents:
        if (folder / "draws").is_dir() and (folder / STORE_MARKER).is_file():
            what = "a campaign store"
        elif (folder / MANIFEST).is_file() and _is_manifest_of(folder):
            what = "a folder clrough wrote"
        else:
            continue
        raise ParameterError(
            name, f"a path outside clrough's run folders and stores ({folder} is {what})", str(path)
        )
    return path


def _is_manifest_of(folder: Path) -> bool:
    try:
        manifest_files(folder)
    except ParameterError:
        return False
    return True


def write_folder(path: str | Path, files: Mapping[str, Any]) -> None:
    """Write ``files`` and their manifest as the folder ``path``, replacing it whole.

    ``files``: {name: numpy array (saved as ``.npy``) or a JSON-able object}. The caller holds
    the output's lock (:func:`output_lock`) and has checked that an existing ``path`` is a
    folder clrough wrote (:func:`owned_files`): of the old folder only the files its manifest
    lists are removed. Leftovers of an interrupted write (``.NAME.tmp-*``, ``.NAME.old-*``
    beside it) are removed when they too are folders clrough wrote, else left alone.
    """
    path = Path(path)
    try:
        _write_folder(path, files)
    except OSError as exc:
        raise WriteError(path, exc) from exc


def _write_folder(path: Path, files: Mapping[str, Any]) -> None:
    with new_folder(path) as tmp:
        for name, content in files.items():
            _write_file(tmp / name, content)


@contextlib.contextmanager
def new_folder(path: str | Path) -> Iterator[Path]:
    """A temporary folder beside ``path`` to fill with regular files; when the block ends
    without error, their manifest is written and the folder replaces ``path`` whole (as
    :func:`write_folder`, whose caller's duties are the same); on error it is removed.

    The new folder has the mode of the one it replaces, else that of a plain ``mkdir``
    (``0o777`` less the umask). The replaced folder is removed once the new one is in
    place; if the swap fails, it is put back."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    for leftover in [
        *path.parent.glob(f".{path.name}.tmp-*"),
        *path.parent.glob(f".{path.name}.old-*"),
    ]:
        _remove_owned(leftover)
    tmp = _sibling_folder(path)
    old = path.with_name(f".{path.name}.old-{tmp.name.rsplit('.tmp-', 1)[1]}")
    try:
        yield tmp
        names = sorted(entry.name for entry in os.scandir(tmp))
        write_bytes(tmp / MANIFEST, json_bytes(_manifest(tmp, names)))
        replacing = path.exists()
        if replacing:
            os.chmod(tmp, stat.S_IMODE(os.stat(path).st_mode))
            os.rename(path, old)
        try:
            os.rename(tmp, path)
        except OSError:
            if replacing:  # put the old folder back
                os.rename(old, path)
            raise
        fsync_folder(path.parent)
        if replacing:
            _remove_owned(old)
    finally:
        if tmp.exists():  # ours, made above: only the regular files in it
            _remove_files(
                tmp, [e.name for e in os.scandir(tmp) if e.is_file(follow_symlinks=False)]
            )


def _sibling_folder(path: Path) -> Path:
    """A new empty folder ``.NAME.tmp-XXXXXXXX`` beside ``path``, of a plain ``mkdir``'s
    mode (the umask applies, unlike :func:`tempfile.mkdtemp`'s 0o700)."""
    while True:
        tmp = path.with_name(f".{path.name}.tmp-{secrets.token_hex(4)}")
        try:
            os.mkdir(tmp, 0o777)
        except FileExistsError:
            continue
        return tmp


def add_to_folder(path: str | Path, name: str, content: Any) -> None:
    """Add (or replace) file ``name`` of the run folder ``path`` and list it in the manifest:
    the file under a temporary name, then the manifest, then the rename. The caller holds the
    folder's lock and has read it through :func:`verify_folder`."""
    path = Path(path)
    tmp = path / f".{name}.tmp-{os.getpid()}"
    try:
        files = manifest_files(path)
        _write_file(tmp, content)
        files[name] = _sha256(tmp)
        write_bytes(path / MANIFEST, json_bytes(_manifest_record(files)))
        os.replace(tmp, path / name)
        fsync_folder(path)
    except OSError as exc:
        raise WriteError(path / name, exc) from exc
    finally:
        tmp.unlink(missing_ok=True)


def _write_file(path: Path, content: Any) -> None:
    with open(path, "xb") as f:
        if isinstance(content, np.ndarray):
            np.save(f, np.ascontiguousarray(content))
        else:
            f.write(json_bytes(content))
        f.flush()
        os.fsync(f.fileno())


def _manifest(folder: Path, names: Iterable[str]) -> dict:
    return _manifest_record({name: _sha256(folder / name) for name in names})


def _manifest_record(files: Mapping[str, str]) -> dict:
    return {"format": MANIFEST_FORMAT, "schema": MANIFEST_SCHEMA, "files": dict(files)}


def manifest_files(path: str | Path) -> dict[str, str]:
    """{file name: SHA-256} of the run folder ``path``'s manifest, or a ParameterError naming
    ``DIR`` unless it is one clrough writes: a regular file, a JSON table with ``files`` a
    table of plain file names to hex SHA-256 digests, and ``format``/``schema`` clrough's
    own (manifests before schema 1 had only ``files``: read as such)."""
    path = Path(path)
    allowed = f"a folder written by clrough, with its {MANIFEST}"
    try:
        manifest = read_json(path / MANIFEST)
    except FileNotFoundError:
        raise ParameterError("DIR", f"{allowed} (there is none)", str(path)) from None
    except (OSError, ValueError) as exc:
        raise ParameterError("DIR", f"{allowed} ({MANIFEST}: {exc})", str(path)) from None
    if not _is_manifest(manifest):
        raise ParameterError("DIR", f"{allowed} ({MANIFEST} is not of clrough's format)", str(path))
    return dict(manifest["files"])


def _is_manifest(manifest: object) -> bool:
    if not isinstance(manifest, dict) or not isinstance(manifest.get("files"), dict):
        return False
    if set(manifest) != {"files"} and (
        manifest.get("format") != MANIFEST_FORMAT
        or manifest.get("schema") != MANIFEST_SCHEMA
        or set(manifest) != {"format", "schema", "files"}
    ):
        return False
    return all(
        _is_plain_name(name)
        and name != MANIFEST
        and isinstance(digest, str)
        and len(digest) == 64
        and all(c in "0123456789abcdef" for c in digest)
        for name, digest in manifest["files"].items()
    )


def _is_plain_name(name: object) -> bool:
    return (
        isinstance(name, str)
        and name not in ("", ".", "..")
        and "/" not in name
        and "\x00" not in name
    )


def owned_files(path: str | Path, name: str = "out") -> dict[str, str]:
    """The manifest of folder ``path`` if clrough can prove it wrote the folder: every entry
    in it is a regular file its manifest lists, with the SHA-256 listed. Else a
    ParameterError naming ``name``, so that nothing of anyone else's is ever replaced."""
    path = Path(path)
    try:
        files = manifest_files(path)
    except ParameterError as exc:
        raise ParameterError(
            name,
            f"a new or empty folder, or a folder clrough wrote "
            f"({exc.allowed.split('(', 1)[-1].rstrip(')')})",
            str(path),
        ) from None
    for entry in os.scandir(path):
        if entry.name == MANIFEST:
            continue
        why = None
        if entry.name not in files:
            why = f"{entry.name} is not in its {MANIFEST}"
        elif not entry.is_file(follow_symlinks=False):
            why = f"{entry.name} is not a regular file"
        elif _sha256(entry.path) != files[entry.name]:
            why = f"{entry.name} was changed since clrough wrote it"
        if why:
            raise ParameterError(
                name,
                f"a new or empty folder, or a folder clrough wrote, unchanged ({why})",
                str(path),
            )
    return files


def _remove_owned(path: Path) -> None:
    """Remove folder ``path`` if it is empty, or if clrough wrote it (:func:`owned_files`):
    its listed files and manifest, then the folder if nothing else is in it. Anything else
    (a symbolic link included: never followed) is left alone."""
    if path.is_symlink() or not path.is_dir():
        return
    with contextlib.suppress(OSError):  # not empty: then only if it is clrough's
        os.rmdir(path)
        return
    try:
        listed = owned_files(path)
    except ParameterError:
        return
    _remove_files(path, [*listed, MANIFEST])


def _remove_files(folder: Path, names: Iterable[str]) -> None:
    """Remove files ``names`` of ``folder``, then the folder if that empties it."""
    for name in names:
        (folder / name).unlink(missing_ok=True)
    with contextlib.suppress(OSError):  # not empty: something not ours is in it; keep it
        os.rmdir(folder)


def verify_folder(path: str | Path, required: Iterable[str], optional: Iterable[str] = ()) -> None:
    """Check the files a reader uses against the manifest of run folder ``path``: each of
    ``required``, and each of ``optional`` that is present or listed, must be a regular file
    that the manifest lists with its SHA-256 (ParameterError naming the file if not)."""
    path = Path(path)
    files = manifest_files(path)
    for name, needed in [*((n, True) for n in required), *((n, False) for n in optional)]:
        if not needed and name not in files and not os.path.lexists(path / name):
            continue
        if name not in files:
            raise ParameterError(name, f"listed in {MANIFEST}, as clrough writes it", str(path))
        try:
            digest = _sha256(path / name)
        except OSError as exc:
            raise ParameterError(
                name,
                f"a regular file, present, as {MANIFEST} lists it ({exc.strerror or exc})",
                str(path),
            ) from None
        if digest != files[name]:
            raise ParameterError(
                name,
                f"unchanged since written (its SHA-256 differs from {MANIFEST})",
                str(path / name),
            )


def _sha256(path: str | Path) -> str:
    with open_regular(path) as f:  # through one small buffer (256 KiB), whatever the file
        return hashlib.file_digest(f, "sha256").hexdigest()
