"""Runs a command that must fail: a non-zero exit code, and output that
matches a regular expression (the error naming the problem), within a
timeout (a hang fails the test).

Usage: pvpython ExpectError.py REGEX TIMEOUT -- COMMAND ARGS...
"""
import os
import re
import signal
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from RunAndCompare import outside_mpi  # noqa: E402

pattern, timeout = sys.argv[1], float(sys.argv[2])
command = sys.argv[4:] if sys.argv[3] == "--" else sys.argv[3:]
process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                           start_new_session=True, env=outside_mpi())
try:
    output, _ = process.communicate(timeout=timeout)
except subprocess.TimeoutExpired:
    os.killpg(process.pid, signal.SIGKILL)
    output, _ = process.communicate()
    sys.stdout.write(output)
    raise SystemExit("HANG: '%s' did not finish within %g s" % (" ".join(command), timeout))
sys.stdout.write(output)
if process.returncode == 0:
    raise SystemExit("'%s' succeeded; it should have failed" % " ".join(command))
if not re.search(pattern, output):
    raise SystemExit("the output does not name the problem (no match for '%s')" % pattern)
print("failed as expected (exit code %d)" % process.returncode)
