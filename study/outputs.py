"""Writing output files safely: never over an input, never over another output, always whole, inside the folder
it was given, and every failure one line naming the file.

The one discipline every ``saa`` sub-command follows (and a new output flag uses):

1. Before any work, ``plan_outputs(inputs, {"--csv": path, "--parquet": path, ...}, folder=None)`` checks every
   output of the command at once and returns them as ``Path``s (``None`` entries pass through). It refuses, with
   one ``OutputError`` line naming the flag and the file: an output that is one of ``inputs`` (also by another name:
   a hard link, ``./x``), two outputs that are one file (one would silently replace the other), an output outside
   ``folder`` (names made from data, e.g. a scenario's name), a folder where a file is wanted (or the reverse:
   flags listed in ``folders``), and a place that cannot be created or written.
2. Each output is then written through ``write_output(path, write)`` (or ``atomic_path`` / ``write_report``): the
   writer gets a temporary path in the same folder, renamed onto ``path`` when complete, so a reader or a crash
   never sees half a file and a failed write leaves the previous file and no temporary. A write that fails (disk
   full, read-only, file too large) becomes one ``OutputError`` line naming the final file, not the temporary.

An existing output file is replaced; the results store of ``saa mc`` is the exception (``study.mc.store``: resumed,
or refused). ``safe_name`` turns a name from data into one path component.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import tempfile
import zlib
from collections.abc import Callable, Iterable, Iterator, Mapping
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


def _inside(path: Path, folder: Path) -> bool:
    return path.resolve().is_relative_to(folder.resolve())


def plan_outputs(
    inputs: Iterable[str | Path | None],
    outputs: Mapping[str, str | Path | None],
    folder: str | Path | None = None,
    folders: Iterable[str] = (),
) -> dict[str, Path | None]:
    """Check all outputs of one command before any work (the module docstring, step 1): ``outputs`` maps a flag (as
    the user wrote it, e.g. ``"--csv"``) to its path or ``None`` (not asked for); ``folders`` names the flags whose
    output is a folder; ``folder``, when given, is where every output must stay. Returns flag -> ``Path``."""
    inputs = [Path(p) for p in inputs if p is not None]
    folders = set(folders)
    given = {flag: Path(p) for flag, p in outputs.items() if p is not None}
    seen: list[tuple[str, Path]] = []
    for flag, path in given.items():
        if folder is not None and not _inside(path, Path(folder)):
            raise OutputError(f"{path}: {flag} would be written outside its folder {folder}; choose a name inside it")
        for other_flag, other in seen:
            if _same(path, other):
                raise OutputError(
                    f"{path}: {flag} and {other_flag} name the same file; one would replace the other; give each "
                    "its own name"
                )
        check_output(path, inputs, flag, folder=flag in folders)
        seen.append((flag, path))
    return {flag: given.get(flag) for flag in outputs}


def write_output(path: str | Path, write: Callable[[Path], object], what: str = "output") -> Path:
    """Write one output whole or not at all (the module docstring, step 2): ``write(tmp)`` fills a temporary file
    beside ``path``, which is renamed onto it; any failure of the file system is one ``OutputError`` naming
    ``path``."""
    path = Path(path)
    with failures_named(path, what), atomic_path(path) as tmp:
        write(tmp)
    return path


@contextlib.contextmanager
def failures_named(path: str | Path, what: str = "output") -> Iterator[None]:
    """Turn a failed write (``OSError``: disk full, read-only, too large; ``zlib.error``: a compressor whose stream
    was cut by one) into one ``OutputError`` line naming ``path`` instead of the temporary file or a traceback."""
    try:
        yield
    except OSError as exc:
        reason = exc.strerror or str(exc) or type(exc).__name__
        raise OutputError(f"{path}: cannot write the {what} ({reason}); nothing was written there") from None
    except zlib.error as exc:
        raise OutputError(f"{path}: cannot write the {what} ({exc}); nothing was written there") from None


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
    with failures_named(pdf, "report"), atomic_path(pdf) as pdf_tmp, atomic_folder(final) as staging:
        written = [Path(p) for p in write(pdf_tmp, staging)]
    return [
        pdf if p == pdf_tmp else final / p.name if staging is not None and p.parent == staging else p for p in written
    ]
