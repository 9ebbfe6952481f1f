"""Result files written atomically, as Rendering/AtomicFile.cxx does for the C++ tools.

A benchmark or study may run for hours and is then interrupted, runs out of disk or points at a folder it
cannot write; the previous report must survive that, and no half-written file may sit under the final name
(study.py reads every OUT/*.json back, and a run's caches are keyed by which files exist). So each file is
written under a temporary name in the target's own folder (a rename is only atomic within one file system),
flushed to the disk and renamed over the target. On any failure the temporary file is removed, the target is
as it was, and the error names the target path: an OSError with the original errno when the system refused,
a RuntimeError otherwise, each chained from the original.

    from atomic_write import atomic_open, save_figure, write_json, write_text
"""
import contextlib
import json
import os


def _create(path):
    """A new file next to `path`: `.NAME.tmp-RANDOM`, hidden and not ending in the result's extension, so
    that globs and the scripts' listings of results (e.g. OUT/*.json) skip one a killed run left. Created
    with O_EXCL and mode 0666 so that the umask applies as for a plain open() (tempfile.mkstemp makes 0600
    files, and os.replace keeps the temporary file's mode)."""
    folder, name = os.path.split(os.path.abspath(path))
    for _ in range(100):
        temporary = os.path.join(folder, f".{name}.tmp-{os.urandom(8).hex()}")
        try:
            os.close(os.open(temporary, os.O_CREAT | os.O_EXCL | os.O_WRONLY | os.O_CLOEXEC, 0o666))
            return temporary
        except FileExistsError:
            continue
    raise FileExistsError(f"no free temporary name next to {path}")


@contextlib.contextmanager
def atomic_open(path, mode="w", **open_kwargs):
    """A file object to write `path` with (mode "w" or "wb"; text defaults to UTF-8), which replaces `path`
    only when the with block ends without an exception."""
    if mode not in ("w", "wt", "wb"):
        raise ValueError(f"atomic_open({path!r}): mode {mode!r} is not a new file's (w, wt or wb)")
    if "b" not in mode:
        open_kwargs.setdefault("encoding", "utf-8")
    temporary = None
    try:
        temporary = _create(path)
        with open(temporary, mode, **open_kwargs) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(temporary, path)
        temporary = None
    except OSError as e:
        message = f"cannot write {path}: {e.strerror or e}"
        raise (OSError(e.errno, message) if e.errno else OSError(message)) from e
    except Exception as e:
        raise RuntimeError(f"cannot write {path}: {e}") from e
    finally:
        if temporary is not None:
            with contextlib.suppress(OSError):
                os.unlink(temporary)
    # Best effort, as in C++: without it a crash may forget the rename, which leaves the previous file.
    with contextlib.suppress(OSError):
        fd = os.open(os.path.dirname(os.path.abspath(path)), os.O_RDONLY | os.O_DIRECTORY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def write_text(path, text, encoding="utf-8"):
    with atomic_open(path, "w", encoding=encoding) as f:
        f.write(text)


def write_json(path, obj, **dump_kwargs):
    # Serialised first, so that an object JSON cannot hold fails before any file is made.
    try:
        text = json.dumps(obj, **dump_kwargs)
    except (TypeError, ValueError) as e:
        raise RuntimeError(f"cannot write {path}: {e}") from e
    write_text(path, text)


def save_figure(fig, path, **savefig_kwargs):
    """fig.savefig into `path`; the format is the path's extension unless format= says otherwise (the
    temporary file's name has no meaningful extension for matplotlib to go by)."""
    savefig_kwargs.setdefault("format", os.path.splitext(path)[1][1:].lower() or None)
    with atomic_open(path, "wb") as f:
        fig.savefig(f, **savefig_kwargs)
