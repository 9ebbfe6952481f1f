"""Run inside the ParaView GUI (paraview --script=GuiSmokeScript.py) by
TestGUI.py: loads the plugin, looks for what the GUI shows (the filter in
the Filters menu's definitions, the readers, the rendering mode in the
representation list), renders a scene file in the GUI's render view and
saves a screenshot. Reports in the JSON file $APV_GUI_RESULT (written last,
atomically, so the driver sees a complete file or none).
"""
import json
import os
import sys
import traceback

result = {"errors": []}
try:
    sys.path.insert(0, os.environ["APV_GUI_SCRIPTS"])
    import apv_paraview
    apv_paraview.load_plugin(os.environ.get("APV_PLUGIN"))
    import paraview.simple as pvs
    from paraview import servermanager
    definitions = servermanager.ProxyManager().SMProxyManager.GetProxyDefinitionManager()
    partitioner = definitions.GetProxyDefinition("filters", "EntropyPartitioner")
    result["filter"] = partitioner is not None
    # The GUI's Filters menu lists the filters whose definition has a
    # ShowInMenu hint (pqProxyGroupMenuManager).
    hints = partitioner.FindNestedElementByName("Hints") if partitioner else None
    menu = hints.FindNestedElementByName("ShowInMenu") if hints else None
    result["filter_menu_category"] = menu.GetAttribute("category") if menu else None
    result["filter_label"] = partitioner.GetAttribute("label") if partitioner else None
    result["readers"] = [name for name in ("VolumeSceneReader", "EntropyPatchReader")
                         if definitions.GetProxyDefinition("sources", name) is not None]
    view = pvs.GetActiveViewOrCreate("RenderView")
    reader, view, display = apv_paraview.show_scene(os.environ["APV_GUI_SCENE"], view=view)
    result["representations"] = list(display.GetProperty("Representation").Available)
    result["representation"] = display.SMProxy.GetProperty("Representation").GetElement(0)
    pvs.Render(view)
    apv_paraview.save_screenshot(os.environ["APV_GUI_OUTPUT"], view, view.ViewSize)
    result["screenshot"] = os.environ["APV_GUI_OUTPUT"]
except BaseException:
    result["errors"].append(traceback.format_exc())
path = os.environ["APV_GUI_RESULT"]
with open(path + ".tmp", "w") as f:
    # default=str: a property value that is not plain JSON still reports.
    json.dump(result, f, indent=1, default=str)
os.replace(path + ".tmp", path)
