"""What the pvbatch scripts share: finding and loading the plugin, reading a
scene file (../shared/docs/SCENES.md) into a ParaView view, and writing the
results atomically.

The scripts run under pvbatch (also `mpiexec -n K pvbatch`) and pvpython.
The plugin is looked for, in this order: --plugin, $APV_PLUGIN, the build
tree next to this folder (build/lib/paraview-plugins/...), and the install
tree (lib/paraview-plugins/... beside bin/). The Python package of the VTK
classes (adaptivevolume) is looked for beside the plugin
(lib/python3/dist-packages).
"""
import json
import os
import sys

PLUGIN_NAME = "AdaptivePreintegratedVolume"
REPRESENTATION = "Adaptive Preintegrated Volume"
_HERE = os.path.dirname(os.path.abspath(__file__))


def plugin_path(explicit=None):
    """The plugin library, or SystemExit naming where it was looked for."""
    relative = os.path.join("lib", "paraview-plugins", PLUGIN_NAME, PLUGIN_NAME + ".so")
    candidates = [
        explicit,
        os.environ.get("APV_PLUGIN"),
        os.path.join(_HERE, "..", "..", "build", relative),
        os.path.join(_HERE, "..", "..", relative),
    ]
    for candidate in candidates:
        if candidate and os.path.isfile(candidate):
            return os.path.abspath(candidate)
    looked = [c for c in candidates if c]
    raise SystemExit(
        "cannot find the plugin %s.so (looked at: %s); build it (scripts/build.sh) "
        "or pass --plugin PATH" % (PLUGIN_NAME, ", ".join(looked)))


def load_plugin(explicit=None):
    """Loads the plugin where ParaView needs it (here, and on the server of a
    client-server connection) and puts the adaptivevolume Python package on
    sys.path. Returns the plugin's path."""
    path = plugin_path(explicit)
    python = os.path.normpath(
        os.path.join(os.path.dirname(path), "..", "..", "python3", "dist-packages"))
    if os.path.isdir(python) and python not in sys.path:
        sys.path.insert(0, python)
    from paraview import servermanager
    import paraview.simple as pvs
    pvs.LoadPlugin(path, remote=False)
    connection = servermanager.ActiveConnection
    if connection is not None and connection.IsRemote():
        pvs.LoadPlugin(path, remote=True)
    return path


def read_scene(path):
    """The scene file as a dict, or SystemExit naming the file and why."""
    try:
        with open(path) as f:
            scene = json.load(f)
    except OSError as e:
        raise SystemExit("cannot read the scene file '%s': %s" % (path, e.strerror))
    except ValueError as e:
        raise SystemExit("the scene file '%s' is not JSON: %s" % (path, e))
    for key in ("volume", "camera", "transfer_function"):
        if key not in scene:
            raise SystemExit("the scene file '%s' has no '%s'" % (path, key))
    return scene


def show_scene(scene_path, view=None):
    """Reads the scene's volume with the plugin's Volume Scene Reader, shows
    it in `view` (a new render view by default) with the adaptive
    representation, the scene's transfer functions, camera, size and
    background. Returns (reader, view, display)."""
    import paraview.simple as pvs
    scene = read_scene(scene_path)
    reader = pvs.VolumeSceneReader(FileName=os.path.abspath(scene_path))
    reader.UpdatePipelineInformation()
    reader.UpdatePipeline()
    arrays = reader.PointData.keys()
    if not arrays:
        raise SystemExit("the volume of '%s' could not be read (see the error above)" % scene_path)
    array = arrays[0]
    if view is None:
        view = pvs.CreateView("RenderView")
    size = scene.get("image_size", [512, 512])
    view.ViewSize = [int(size[0]), int(size[1])]
    prepare_view(view, scene.get("background", [0.0, 0.0, 0.0]))
    display = pvs.Show(reader, view)
    display.SetRepresentationType(REPRESENTATION)
    pvs.ColorBy(display, ("POINTS", array))
    apply_transfer_function(display, array, scene["transfer_function"])
    apply_camera(view, scene["camera"])
    # paraview.simple resets the camera at the first Render: keep the scene's.
    pvs._DisableFirstRenderCameraReset()
    return reader, view, display


def prepare_view(view, background):
    """A view that shows the scene's image as it is: no orientation axes,
    the scene's background, and no FXAA (on by default in ParaView 5.11's
    parallel render views: it blurs the volume's edges, by up to 32/255 on
    the engine scene)."""
    view.OrientationAxesVisibility = 0
    if hasattr(view, "UseColorPaletteForBackground"):
        view.UseColorPaletteForBackground = 0
    view.Background = background
    if hasattr(view, "UseFXAA"):
        view.UseFXAA = 0


def apply_transfer_function(display, array, tf):
    """The scene's piecewise-linear opacity and RGB colour (clamped outside
    their points, as the command line builds them), fixed: no automatic
    rescaling, no discretisation."""
    import paraview.simple as pvs
    lut = pvs.GetColorTransferFunction(array)
    lut.AutomaticRescaleRangeMode = "Never"
    lut.ColorSpace = "RGB"
    lut.Discretize = 0
    lut.RGBPoints = [v for point in tf["color_points"] for v in point]
    opacity = pvs.GetOpacityTransferFunction(array)
    opacity.AllowDuplicateScalars = 1
    # (x, value, midpoint 0.5, sharpness 0): piecewise linear.
    opacity.Points = [v for x, a in tf["opacity_points"] for v in (x, a, 0.5, 0.0)]
    display.LookupTable = lut
    display.ScalarOpacityFunction = opacity
    display.ScalarOpacityUnitDistance = float(tf.get("scalar_opacity_unit_distance", 1.0))
    apply_lighting(display, tf)


def apply_lighting(display, tf):
    """The scene's lighting keys (vtkVolumeProperty's meaning and VTK 9.2's
    defaults, as the command line reads them). The view keeps ParaView's
    own lights (its light kit), not the scene's white headlight: their
    ambient colour is black, so `ambient` does nothing here, as with VTK's
    mappers in ParaView. ParaView 5.11's volume representation has no
    gradient opacity function, so a scene with one is refused by name."""
    if "gradient_opacity_points" in tf:
        raise SystemExit("transfer_function.gradient_opacity_points: ParaView 5.11's volume "
                         "representation has no gradient opacity; render this scene with "
                         "apvRenderVolume, or remove the key")
    display.Shade = 1 if tf.get("shade", False) else 0
    display.Ambient = float(tf.get("ambient", 0.1))
    display.Diffuse = float(tf.get("diffuse", 0.7))
    display.Specular = float(tf.get("specular", 0.2))
    display.SpecularPower = float(tf.get("specular_power", 10.0))


def apply_camera(view, camera):
    """vtkCamera's meaning for every key. ParaView resets the clipping range
    to the visible props before each render; the volume is then never
    clipped, which is what the scene's range is chosen for too."""
    view.CameraPosition = camera["position"]
    view.CameraFocalPoint = camera["focal_point"]
    view.CameraViewUp = camera["view_up"]
    view.CameraViewAngle = float(camera.get("view_angle", 30.0))
    view.CameraParallelProjection = 1 if camera.get("parallel_projection", False) else 0
    view.CameraParallelScale = float(camera.get("parallel_scale", 1.0))


def adaptive_mapper(display):
    """The vtkAdaptivePreintegratedVolumeMapper behind `display` in this
    process (on process 0 of pvbatch, the one that holds the image)."""
    import adaptivevolume.vtkAdaptiveVolumeRendering  # noqa: F401 (registers the class)
    composite = display.GetClientSideObject()
    active = composite.GetActiveRepresentation()
    return active.GetActor().GetMapper()


def save_screenshot(path, view, size):
    """SaveScreenshot to a temporary name in the same folder, then renamed:
    a failed write leaves any previous file as it was."""
    import paraview.simple as pvs
    folder = os.path.dirname(os.path.abspath(path)) or "."
    if not os.path.isdir(folder):
        raise SystemExit("cannot write '%s': the folder '%s' does not exist" % (path, folder))
    base, extension = os.path.splitext(path)
    temporary = "%s.tmp-%d%s" % (base, os.getpid(), extension)
    try:
        if not pvs.SaveScreenshot(temporary, view, ImageResolution=list(size)):
            raise SystemExit("cannot write the screenshot '%s'" % path)
        os.replace(temporary, path)
    finally:
        if os.path.exists(temporary):
            os.remove(temporary)


def add_representation_options(parser):
    """The representation's main options as command-line flags."""
    parser.add_argument("--sampling", choices=["adaptive", "uniform"], default=None)
    parser.add_argument("--sample-distance", type=float, default=None,
                        help="uniform sampling step in world units (0: half a voxel)")
    parser.add_argument("--tolerance-error", type=float, default=None)
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--compositing-path", choices=["auto", "packages", "images"],
                        default=None)


def apply_representation_options(display, args):
    if args.sampling is not None:
        display.SamplingMethod = ("Adaptive (extremal points)" if args.sampling == "adaptive"
                                  else "Uniform")
    if args.sample_distance is not None:
        display.SampleDistance = args.sample_distance
    if args.tolerance_error is not None:
        display.ToleranceError = args.tolerance_error
    if args.threads is not None:
        display.VolumeNumberOfThreads = args.threads
    if args.compositing_path is not None:
        display.DistributedCompositing = {"auto": "Automatic", "packages": "Ordered packages",
                                          "images": "Images"}[args.compositing_path]


def process_count():
    from paraview import servermanager
    return servermanager.vtkProcessModule.GetProcessModule().GetNumberOfLocalPartitions()
