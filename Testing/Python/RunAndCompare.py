"""Runs a command that writes an image, then compares the image with
references: the RMSE of RGB in 8-bit units must be at most --max-rmse
against each. A command that outlives --timeout is killed with its process
group and fails the test as a hang.

Usage: pvpython RunAndCompare.py --image OUT.png --reference REF.png
           [--reference REF2.png] [--max-rmse 2] [--max-difference 255]
           [--timeout 300] [--expect TEXT] -- COMMAND ARGS...

--max-difference: the largest difference of one channel of one pixel (8-bit
units) allowed against each reference.

--expect: a line the command must print (for example the process count).
"""
import argparse
import os
import signal
import subprocess
import sys

import numpy
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOImage import vtkPNGReader


def outside_mpi():
    """This environment without Open MPI's variables: pvpython is itself an
    MPI process, and its variables would make a child mpiexec believe it
    runs inside this job (it then exits at once, silently)."""
    return {k: v for k, v in os.environ.items()
            if not k.startswith(("OMPI_", "PMIX_", "OPAL_", "PRTE_", "PMI_"))}


def stop(process, grace=20):
    """Ends a process started with start_new_session=True, and its group:
    SIGTERM, then SIGKILL after `grace` seconds."""
    if process.poll() is None:
        os.killpg(process.pid, signal.SIGTERM)
        try:
            process.wait(timeout=grace)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()


def load(path):
    if not os.path.isfile(path):
        raise SystemExit("no image '%s'" % path)
    reader = vtkPNGReader()
    reader.SetFileName(path)
    reader.Update()
    image = reader.GetOutput()
    width, height, _ = image.GetDimensions()
    pixels = vtk_to_numpy(image.GetPointData().GetScalars())
    return pixels.reshape(height, width, -1)[:, :, :3].astype(float)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--image", required=True)
    parser.add_argument("--reference", action="append", default=[])
    parser.add_argument("--max-rmse", type=float, default=2.0)
    parser.add_argument("--max-difference", type=float, default=255.0)
    parser.add_argument("--timeout", type=float, default=300.0)
    parser.add_argument("--expect", action="append", default=[])
    parser.add_argument("command", nargs=argparse.REMAINDER)
    args = parser.parse_args()
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not command:
        raise SystemExit("no command to run")
    if os.path.exists(args.image):
        os.remove(args.image)

    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               text=True, start_new_session=True, env=outside_mpi())
    try:
        output, _ = process.communicate(timeout=args.timeout)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        output, _ = process.communicate()
        sys.stdout.write(output)
        raise SystemExit("HANG: '%s' did not finish within %g s" % (" ".join(command),
                                                                     args.timeout))
    sys.stdout.write(output)
    if process.returncode != 0:
        raise SystemExit("'%s' failed with exit code %d" % (" ".join(command),
                                                            process.returncode))
    for text in args.expect:
        if text not in output:
            raise SystemExit("the command did not print '%s'" % text)

    compare(args.image, args.reference, args.max_rmse, args.max_difference)


def compare(image_path, references, max_rmse, max_difference=255.0):
    """SystemExit unless the image is within max_rmse and max_difference
    (8-bit units) of every reference."""
    image = load(image_path)
    if image.max() < 16:
        raise SystemExit("'%s' is (nearly) black: brightest channel %g" % (image_path,
                                                                         image.max()))
    failures = []
    for path in references:
        reference = load(path)
        if reference.shape != image.shape:
            failures.append("'%s' is %s, the reference '%s' %s" % (
                image_path, image.shape[:2], path, reference.shape[:2]))
            continue
        difference = image - reference
        rmse = float(numpy.sqrt((difference ** 2).mean()))
        print("against %s: rmse %.3f / 255, max %d, pixels off by more than 8: %d"
              % (path, rmse, int(abs(difference).max()),
                 int((abs(difference).max(axis=2) > 8).sum())))
        if rmse > max_rmse:
            failures.append("'%s' differs from '%s' by rmse %.3f / 255 (> %g)"
                            % (image_path, path, rmse, max_rmse))
        if abs(difference).max() > max_difference:
            failures.append("'%s' differs from '%s' by up to %d / 255 in a channel (> %g)"
                            % (image_path, path, abs(difference).max(), max_difference))
    if failures:
        raise SystemExit("\n".join(failures))


if __name__ == "__main__":
    main()
