#!/usr/bin/python3
"""Tests of atomic_write.py (ctest Bench.AtomicWrites): every helper writes what it is given, and a failed
write (the folder is not a folder; the file size limit, which fails a write with EFBIG as a full disk does)
raises an error naming the path, leaves the previous file byte for byte and leaves no temporary file.

    /usr/bin/python3 Testing/Bench/test_atomic_write.py

Exit status 0 when every check passes; prints each check.
"""
import csv
import importlib.util
import json
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from atomic_write import atomic_open, save_figure, write_json, write_text  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
failures = []


def check(ok, what):
    print(("ok: " if ok else "FAILED: ") + what, flush=True)
    if not ok:
        failures.append(what)


def read(path):
    with open(path, "rb") as f:
        return f.read()


def figure():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    fig, ax = plt.subplots(figsize=(3, 3))
    # Noise does not compress: the PNG is far above the child's 1 KiB limit.
    ax.imshow(np.random.default_rng(1).random((200, 200)))
    return fig


def have_matplotlib():
    return importlib.util.find_spec("matplotlib") is not None


def write_csv(path, rows):
    with atomic_open(path, "w", newline="") as f:
        csv.writer(f).writerows(rows)


def write_bytes(path, data):
    with atomic_open(path, "wb") as f:
        f.write(data)


def contents(folder, matplotlib):
    text = "Accuracy–time, R², \"quoted\"\nsecond line\n"
    p = os.path.join(folder, "a.md")
    write_text(p, "old")
    write_text(p, text)
    check(read(p) == text.encode("utf-8"), "write_text replaces a file with the text, UTF-8")
    umask = os.umask(0)
    os.umask(umask)
    check(os.stat(p).st_mode & 0o777 == 0o666 & ~umask,
          f"the file's mode follows the umask ({oct(os.stat(p).st_mode & 0o777)}), not mkstemp's 0600")

    p = os.path.join(folder, "a.json")
    obj = {"x": [1, 2.5, None], "nan": float("nan"), "name": "ü"}
    write_json(p, obj, indent=1)
    check(read(p) == json.dumps(obj, indent=1).encode("utf-8"), "write_json writes json.dumps(obj, **kwargs)")
    try:
        write_json(p, {"not JSON": object()})
        check(False, "write_json of an object JSON cannot hold raises")
    except RuntimeError as e:
        check(p in str(e) and read(p) == json.dumps(obj, indent=1).encode("utf-8"),
              f"write_json of an object JSON cannot hold: RuntimeError naming the path, file unchanged: {e}")

    p = os.path.join(folder, "a.csv")
    rows = [["name", "args"], ["uniform-1/2", "--sampling uniform, \"x\""], ["b", "line\nbreak"]]
    write_csv(p, rows)
    with open(p, newline="") as f:
        back = list(csv.reader(f))
    check(back == rows and b"\r\n" in read(p), "atomic_open(newline=\"\") for csv.writer: the rows read back")

    p = os.path.join(folder, "a.raw")
    data = bytes(range(256)) * 10
    write_bytes(p, data)
    check(read(p) == data, "atomic_open(\"wb\") writes the bytes")

    if matplotlib:
        fig = figure()
        for ext, magic in ((".png", b"\x89PNG"), (".svg", b"<?xml"), (".pdf", b"%PDF")):
            p = os.path.join(folder, "figure" + ext)
            save_figure(fig, p, dpi=50)
            check(read(p).startswith(magic), f"save_figure writes {ext[1:]} for a {ext} path")
        p = os.path.join(folder, "figure.dat")
        save_figure(fig, p, format="png")
        check(read(p).startswith(b"\x89PNG"), "save_figure's format= overrides the extension")

    left = sorted(f for f in os.listdir(folder) if ".tmp-" in f)
    check(not left, f"no temporary file left after the writes {left}")


def failing_folder(folder, matplotlib):
    """The target's folder is a regular file (root ignores permissions, so this is the unwritable folder)."""
    blocker = os.path.join(folder, "not-a-folder")
    write_text(blocker, "a file")
    p = os.path.join(blocker, "out.txt")
    helpers = [("write_text", lambda: write_text(p, "x")), ("write_json", lambda: write_json(p, {"a": 1})),
               ("atomic_open", lambda: write_csv(p, [["a"]]))]
    if matplotlib:
        helpers.append(("save_figure", lambda: save_figure(figure(), os.path.join(blocker, "out.png"))))
    for name, call in helpers:
        try:
            call()
            check(False, f"{name} into a folder that is a file raises")
        except (OSError, RuntimeError) as e:
            check(blocker in str(e) and isinstance(e, OSError),
                  f"{name} into a folder that is a file: OSError naming the path: {e}")
    check(read(blocker) == b"a file", "the file in the way is unchanged")

    # An exception in the with block is a failed write too: the previous file stays.
    p = os.path.join(folder, "kept.csv")
    write_text(p, "previous\n")
    for error in (KeyError("seconds"), KeyboardInterrupt()):
        try:
            with atomic_open(p, "w", newline="") as f:
                f.write("new, partial\n" * 1000)
                raise error
        except RuntimeError as e:
            check(p in str(e) and isinstance(e.__cause__, KeyError),
                  f"an exception in the with block: RuntimeError naming the path, from it: {e}")
        except KeyboardInterrupt:
            check(isinstance(error, KeyboardInterrupt), "KeyboardInterrupt passes through unchanged")
        check(read(p) == b"previous\n", f"after {type(error).__name__} the previous file is unchanged")
    left = sorted(f for f in os.listdir(folder) if ".tmp-" in f)
    check(not left, f"no temporary file left after the failed writes {left}")


CHILD = r"""
import json, os, resource, signal, sys
sys.path.insert(0, sys.argv[1])
from atomic_write import atomic_open, save_figure, write_json, write_text
folder, matplotlib = sys.argv[2], sys.argv[3] == "1"
if matplotlib:
    import test_atomic_write
    fig = test_atomic_write.figure()  # before the limit: matplotlib may write its font cache
big = "0123456789abcdef" * 6400  # 100 KB
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, (1024, 1024))

def csv_rows(p):
    import csv
    with atomic_open(p, "w", newline="") as f:
        csv.writer(f).writerows([[big[i:i + 100]] for i in range(0, len(big), 100)])

def raw(p):
    with atomic_open(p, "wb") as f:
        f.write(big.encode())

calls = {"write_text": lambda p: write_text(p, big), "write_json": lambda p: write_json(p, {"a": big}),
         "atomic_open": csv_rows, "atomic_open wb": raw}
if matplotlib:
    calls["save_figure"] = lambda p: save_figure(fig, p, dpi=100)
report = {}
for name, call in calls.items():
    p = os.path.join(folder, name.replace(" ", "-") + (".png" if name == "save_figure" else ".out"))
    try:
        call(p)
        report[name] = None
    except (OSError, RuntimeError) as e:
        report[name] = f"{type(e).__name__}: {e}"
print(json.dumps(report))
"""


def short_write(folder, matplotlib):
    names = ["write_text", "write_json", "atomic_open", "atomic_open wb"] + (["save_figure"] if matplotlib else [])
    before = {}
    for name in names:
        p = os.path.join(folder, name.replace(" ", "-") + (".png" if name == "save_figure" else ".out"))
        # Larger than the limit, to show that the limit concerns the new file only.
        before[p] = f"the earlier {name} file\n".encode() * 200
        write_bytes(p, before[p])
    env = dict(os.environ, MPLCONFIGDIR=os.path.join(os.path.dirname(folder), "mpl"))
    child = subprocess.run([sys.executable, "-c", CHILD, HERE, folder, "1" if matplotlib else "0"],
                           capture_output=True, text=True, env=env, timeout=100)
    check(child.returncode == 0, f"the child with RLIMIT_FSIZE 1 KiB ran (status {child.returncode}) "
          f"{child.stderr[-2000:]}")
    try:
        report = json.loads(child.stdout.strip().splitlines()[-1])
    except (ValueError, IndexError):
        check(False, f"the child's report: {child.stdout!r}")
        return
    for name in names:
        p = os.path.join(folder, name.replace(" ", "-") + (".png" if name == "save_figure" else ".out"))
        message = report.get(name)
        check(message is not None and p in message and "OSError" in message and "too large" in message,
              f"{name}, 100 KB under a 1 KiB limit: fails naming the path: {message}")
        check(read(p) == before[p], f"{name}: the earlier file is byte for byte unchanged")
    left = sorted(f for f in os.listdir(folder) if not any(f == os.path.basename(p) for p in before))
    check(not left, f"short writes: no other file in the folder {left}")


def main():
    matplotlib = have_matplotlib()
    with tempfile.TemporaryDirectory(prefix="apv-atomic-") as top:
        for name in ("contents", "folder", "short"):
            os.mkdir(os.path.join(top, name))
        contents(os.path.join(top, "contents"), matplotlib)
        failing_folder(os.path.join(top, "folder"), matplotlib)
        short_write(os.path.join(top, "short"), matplotlib)
    if not matplotlib:
        print(f"note: matplotlib is not importable by {sys.executable}: save_figure not tested")
    if failures:
        print(f"{len(failures)} check(s) failed", file=sys.stderr)
        return 1
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
