"""Output folders of the command line, written so that a run that did not finish never
looks finished (private).

:class:`OutputDir` checks ``--out`` before anything is simulated, gives the writers a
temporary folder beside it (``.<name>.partial-XXXX``) and, at :meth:`OutputDir.commit`,
writes the manifest :data:`MANIFEST` (the msvctl version, the command and every file of
the run) and moves the folder into place in one rename. An interrupted or failed run
leaves no ``--out`` folder (its temporary folder is removed; a killed process leaves only
the ``.partial`` one). Only a folder with a manifest holds a finished run.

An existing ``--out``:

- a file: refused;
- empty, or the folder of an earlier msvctl run (its manifest lists every file in it): it
  is replaced by the new run, so no file of the old run is left beside the new report;
- any other non-empty folder: refused, unless ``force``: the new files are then written
  into it, the files of an earlier run (by its manifest) removed, other files kept (so is
  the working directory or a folder holding it: it is never renamed away).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path
from types import TracebackType
from typing import Any

from msvctl.errors import MsvError

__all__ = ["MANIFEST", "OutputDir", "OutputError", "add_to_run"]

#: Name of the manifest a finished run's folder holds (written last).
MANIFEST = "msvctl-run.json"


class OutputError(MsvError):
    """``--out`` cannot receive the run (reported before anything is simulated)."""


def _manifest_files(folder: Path) -> set[str] | None:
    """Files the folder's manifest lists (None: no readable manifest)."""
    try:
        data = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
        files = data["files"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
        return None
    return set(files)


def _entries(folder: Path) -> set[str]:
    """Every entry below ``folder``, as POSIX paths relative to it (folders end in '/')."""
    out = set()
    for p in folder.rglob("*"):
        rel = p.relative_to(folder).as_posix()
        out.add(rel + "/" if p.is_dir() and not p.is_symlink() else rel)
    return out


class OutputDir:
    """The output folder of one command (see the module docstring).

    Args:
        target: the ``--out`` folder.
        force: write into a non-empty folder that is not an earlier run's.
        option: the option's name in messages.

    Raises:
        OutputError: ``target`` is a file, or a folder with other files and not ``force``.
        OSError: the temporary folder cannot be created (e.g. a parent is a file).
    """

    def __init__(self, target: str | os.PathLike[str], *, force: bool = False,
                 option: str = "--out") -> None:
        self.target = Path(target)  # as given, for messages and printed paths
        self._abs = self.target.absolute()
        self._mode = "new"
        if self.target.is_symlink() or self.target.exists():
            if not self.target.is_dir():
                raise OutputError(f"{option} {self.target}: is a file, not a folder")
            present = _entries(self.target)
            listed = _manifest_files(self.target)
            if not present:
                self._mode = "empty"
            elif listed is not None and present <= listed | {MANIFEST}:
                self._mode = "replace"
            elif force:
                self._mode = "merge"
            else:
                other = sorted(present - (listed or set()) - {MANIFEST})
                shown = ", ".join(other[:3]) + (", ..." if len(other) > 3 else "")
                raise OutputError(
                    f"{option} {self.target}: the folder holds files that are not an earlier "
                    f"msvctl run's ({shown}); choose another folder or add --force (keeps "
                    "them, replaces an earlier run's files)"
                )
            here = self._abs.resolve()
            cwd = Path.cwd().resolve()
            if cwd == here or here in cwd.parents:
                self._mode = "merge"  # never rename away the working directory
        parent = self._abs.parent
        parent.mkdir(parents=True, exist_ok=True)
        self.path = Path(tempfile.mkdtemp(prefix=f".{self._abs.name}.partial-", dir=parent))
        self._done = False

    def __enter__(self) -> OutputDir:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.discard()

    def final(self, path: str | os.PathLike[str]) -> Path:
        """Where a file written into :attr:`path` ends up after :meth:`commit`."""
        p = Path(path)
        try:
            return self.target / p.relative_to(self.path)
        except ValueError:
            return p

    def final_text(self, text: str) -> str:
        """``text`` with the temporary folder's path replaced by the target's."""
        return text.replace(str(self.path), str(self.target))

    def commit(self, info: dict[str, Any] | None = None) -> Path:
        """Write the manifest and move the run into place; returns the target folder."""
        files = sorted(e for e in _entries(self.path) if not e.endswith("/"))
        manifest = {**(info or {}), "files": files}
        (self.path / MANIFEST).write_text(json.dumps(manifest, indent=2) + "\n",
                                          encoding="utf-8")
        if self._mode in ("new", "empty", "replace"):
            old = None
            if self._mode == "empty":
                self._abs.rmdir()
            elif self._mode == "replace":
                old = Path(tempfile.mkdtemp(prefix=f".{self._abs.name}.old-",
                                            dir=self.path.parent))
                os.replace(self._abs, old / "run")
            os.replace(self.path, self._abs)
            if old is not None:
                shutil.rmtree(old, ignore_errors=True)
        else:  # merge into a folder with other files: the manifest goes first and last
            earlier = _manifest_files(self._abs) or set()
            (self._abs / MANIFEST).unlink(missing_ok=True)
            for name in sorted(earlier):
                victim = self._abs / name
                inside = not Path(name).is_absolute() and ".." not in Path(name).parts
                if inside and (victim.is_file() or victim.is_symlink()):
                    victim.unlink()
            self._abs.mkdir(parents=True, exist_ok=True)
            for name in files:
                dest = self._abs / name
                dest.parent.mkdir(parents=True, exist_ok=True)
                os.replace(self.path / name, dest)
            os.replace(self.path / MANIFEST, self._abs / MANIFEST)
            shutil.rmtree(self.path, ignore_errors=True)
        self._done = True
        return self.target

    def discard(self) -> None:
        """Remove the temporary folder (nothing of an unfinished run stays)."""
        if not self._done:
            shutil.rmtree(self.path, ignore_errors=True)
            self._done = True


def add_to_run(folder: str | os.PathLike[str], name: str, write: Any) -> Path:
    """Add one file to a folder, atomically, and to its manifest if it is a finished run's.

    ``write(path)`` writes the file at a temporary path in ``folder`` and returns the path
    it wrote (numpy may add a suffix); it is renamed to ``folder / name``, so that an
    interruption leaves no partial file under that name. For files that belong to the
    run already in the folder (``msvctl campaign --replay`` beside its campaign): a later
    run into the folder replaces them with the rest.
    """
    d = Path(folder)
    d.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{name}.partial-", suffix=Path(name).suffix, dir=d)
    os.close(fd)
    try:
        written = Path(write(Path(tmp)))
        if written != Path(tmp):
            Path(tmp).unlink(missing_ok=True)
        dest = d / name
        os.replace(written, dest)
    except BaseException:
        for q in d.glob(f".{name}.partial-*"):
            q.unlink(missing_ok=True)
        raise
    listed = _manifest_files(d)
    if listed is not None and name not in listed:
        data = json.loads((d / MANIFEST).read_text(encoding="utf-8"))
        data["files"] = sorted(listed | {name})
        tmp_manifest = d / f".{MANIFEST}.partial"
        tmp_manifest.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
        os.replace(tmp_manifest, d / MANIFEST)
    return dest
