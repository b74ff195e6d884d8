"""Writing output files safely: never over an input, always whole (temp file + rename), names made path-safe.

Every command that writes a file (``saa export``, ``report``, ``run``, ``demo``, ``mc``) checks its outputs with
``check_output`` before any work, and writes each one through ``atomic_path`` (a temporary file in the same folder,
renamed into place when complete: a reader, or a crash, never sees half a file). An existing output file is
replaced; the results store of ``saa mc`` is the exception (``study.mc.store``: resumed, or refused).
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

from study.errors import SAAStudyError


class OutputError(SAAStudyError, ValueError):
    """An output path that cannot be written: it is an input, a folder, or its folder cannot be written."""


def safe_name(name: str, default: str = "output") -> str:
    """``name`` as one path component: letters, digits, ``.``, ``_``, ``-`` only, no leading dot (so ``../../x``
    or ``/etc/x`` stay inside the output folder)."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", str(name)).strip("._") or default


def _same(a: Path, b: Path) -> bool:
    if a.resolve() == b.resolve():
        return True
    with contextlib.suppress(OSError):
        return a.exists() and b.exists() and os.path.samefile(a, b)
    return False


def check_output(
    path: str | Path, inputs: Iterable[str | Path | None] = (), what: str = "output", folder: bool = False
) -> Path:
    """Refuse (``OutputError``, one line) an output that is one of ``inputs``, a folder where a file is wanted (or
    a file where a folder is wanted), or in a folder that cannot be created or written. Creates missing parent
    folders. Returns the path."""
    path = Path(path)
    for given in inputs:
        if given is not None and _same(path, Path(given)):
            raise OutputError(
                f"{path}: {what} is the input {given}; writing it would destroy the input; choose another name"
            )
    if not folder and path.is_dir():
        raise OutputError(f"{path}: {what} is a folder; give a file name inside it")
    if folder and path.exists() and not path.is_dir():
        raise OutputError(f"{path}: {what} must be a folder, and a file of that name exists; choose another name")
    parent = path.resolve().parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(
            f"{path}: cannot create the folder {parent} for the {what} ({exc.strerror}); choose another place"
        ) from None
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"{path}: the folder {parent} is not writable; choose another place for the {what}")
    return path


def _umask() -> int:
    # Linux reports it without changing it; os.umask() must set it to read it (a race with other threads).
    with contextlib.suppress(OSError, ValueError):
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path beside ``path`` to write to; renamed onto ``path`` when the block ends without error,
    deleted otherwise."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.resolve().parent, prefix=f".{path.name}.", suffix=f".tmp{path.suffix}")
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        # mkstemp creates 0600; a result file gets the mode any new file gets under the user's umask.
        os.chmod(tmp_path, 0o666 & ~_umask())
        os.replace(tmp_path, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()


@contextlib.contextmanager
def atomic_folder(folder: str | Path | None) -> Iterator[Path | None]:
    """A temporary folder beside ``folder`` to write files into; each file is then renamed into ``folder``
    (created if missing; files of other names in it are kept). ``None`` passes through."""
    if folder is None:
        yield None
        return
    folder = Path(folder)
    tmp = Path(tempfile.mkdtemp(dir=folder.resolve().parent, prefix=f".{folder.name}.", suffix=".tmp"))
    try:
        yield tmp
        folder.mkdir(parents=True, exist_ok=True)
        for item in sorted(tmp.iterdir()):
            os.replace(item, folder / item.name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def write_report(write, pdf: str | Path, png_dir: str | Path | None = None) -> list[Path]:
    """Call ``write(pdf_tmp, png_tmp_or_None) -> paths`` on staging paths, then rename everything into place;
    returns the final paths (the PDF first)."""
    pdf = Path(pdf)
    final = Path(png_dir) if png_dir is not None else None
    with atomic_path(pdf) as pdf_tmp, atomic_folder(final) as staging:
        written = [Path(p) for p in write(pdf_tmp, staging)]
    return [
        pdf if p == pdf_tmp else final / p.name if staging is not None and p.parent == staging else p for p in written
    ]
