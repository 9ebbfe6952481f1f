"""Client-server: pvserver under mpiexec with 2 processes on loopback, and
this pvpython as its client. The client loads the plugin on both sides,
renders a scene file with the Adaptive Preintegrated Volume representation
(remote rendering: the server's processes render and composite, the client
receives the image), saves a screenshot and compares it with the
command-line render of the same scene (RMSE at most 2/255).

Usage: pvpython TestClientServer.py MPIEXEC PVSERVER SCENE OUTPUT.png REFERENCE.png
"""
import os
import socket
import subprocess
import sys
import time

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(here, "..", "..", "ParaView", "Scripts"))
import apv_paraview  # noqa: E402

sys.path.insert(0, here)
import RunAndCompare  # noqa: E402

mpiexec, pvserver, scene, output, reference = sys.argv[1:6]

# A free port on loopback (taken by pvserver a moment later).
probe = socket.socket()
probe.bind(("127.0.0.1", 0))
port = probe.getsockname()[1]
probe.close()

# The server's output goes to a file, polled for its "Accepting
# connection" line (through a pipe it arrives only when the buffer fills).
log_path = output + ".server.log"
log = open(log_path, "w")
server = subprocess.Popen(
    [mpiexec, "--allow-run-as-root", "--oversubscribe", "-np", "2", pvserver,
     "--server-port=%d" % port, "--force-offscreen-rendering"],
    stdout=log, stderr=subprocess.STDOUT, text=True, start_new_session=True, env=RunAndCompare.outside_mpi())


def server_output():
    with open(log_path) as f:
        return f.read()


def wait_until_ready(seconds):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if "Accepting connection" in server_output():
            return True
        if server.poll() is not None:
            return False
        time.sleep(0.2)
    return False


try:
    if not wait_until_ready(90):
        raise SystemExit("pvserver did not accept connections within 90 s:\n" + server_output())
    import paraview.simple as pvs
    pvs.Connect("localhost", port)
    apv_paraview.load_plugin()
    from paraview import servermanager
    ranks = servermanager.ActiveConnection.GetNumberOfDataPartitions()
    if ranks != 2:
        raise SystemExit("the server has %d processes, not 2" % ranks)
    reader, view, display = apv_paraview.show_scene(scene)
    start = time.perf_counter()
    pvs.Render(view)
    print("remote frame seconds: %.3f" % (time.perf_counter() - start))
    apv_paraview.save_screenshot(output, view, view.ViewSize)
    pvs.Disconnect()
finally:
    RunAndCompare.stop(server)
    log.close()
    sys.stdout.write("".join(server_output().splitlines(True)[-20:]))

# The comparison, in this process (the client's image).

RunAndCompare.compare(output, [reference], 2.0, 2.0)
