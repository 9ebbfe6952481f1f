"""The GUI smoke test: the ParaView GUI (under the test's X server) runs
GuiSmokeScript.py, which loads the plugin, lists the filter, readers and
rendering mode, renders a scene file in the GUI's view and saves a
screenshot. This driver waits for its report (the GUI has no way to quit
from a script in 5.11: it is stopped once the report is in), then checks
it and compares the screenshot with the command-line render (RMSE at most
2/255).

Usage: pvpython TestGUI.py PARAVIEW SCENE OUTPUT.png REFERENCE.png
"""
import json
import os
import subprocess
import sys
import time

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, here)
import RunAndCompare  # noqa: E402

paraview, scene, output, reference = sys.argv[1:5]
report = output + ".json"
for stale in (report, output):
    if os.path.exists(stale):
        os.remove(stale)
environment = dict(os.environ)
environment.update({
    "APV_GUI_SCRIPTS": os.path.join(here, "..", "..", "ParaView", "Scripts"),
    "APV_GUI_SCENE": scene,
    "APV_GUI_OUTPUT": output,
    "APV_GUI_RESULT": report,
})
log = open(output + ".log", "w")
# --dr: the GUI's default settings, not the user's (as ParaView's own GUI
# tests run it), and no first-start dialog that would wait for a click.
gui = subprocess.Popen([paraview, "--dr", "--script=" + os.path.join(here, "GuiSmokeScript.py")],
                       stdout=log, stderr=subprocess.STDOUT, env=environment,
                       start_new_session=True)
deadline = time.monotonic() + 150
while time.monotonic() < deadline and not os.path.exists(report) and gui.poll() is None:
    time.sleep(0.5)
RunAndCompare.stop(gui)
log.close()
if not os.path.exists(report):
    sys.stdout.write(open(output + ".log").read()[-4000:])
    raise SystemExit("the GUI did not report within 150 s (or quit before)")
result = json.load(open(report))
print(json.dumps(result, indent=1))
failures = list(result.get("errors", []))
if not result.get("filter") or result.get("filter_label") != "Entropy Partitioner":
    failures.append("the GUI has no 'Entropy Partitioner' filter")
if not result.get("filter_menu_category"):
    failures.append("the Entropy Partitioner is not in a Filters menu category")
if sorted(result.get("readers", [])) != ["EntropyPatchReader", "VolumeSceneReader"]:
    failures.append("readers missing: %s" % result.get("readers"))
if "Adaptive Preintegrated Volume" not in result.get("representations", []):
    failures.append("the representation list lacks 'Adaptive Preintegrated Volume': %s"
                    % result.get("representations"))
if result.get("representation") != "Adaptive Preintegrated Volume":
    failures.append("the volume is shown as '%s'" % result.get("representation"))
if failures:
    raise SystemExit("\n".join(failures))
RunAndCompare.compare(output, [reference], 2.0, 2.0)
