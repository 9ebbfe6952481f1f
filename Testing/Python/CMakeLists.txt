# ParaView-side tests (label: paraview; under MPI also: mpi).
find_program(APV_PVBATCH pvbatch REQUIRED)
find_program(APV_MPIEXEC NAMES mpiexec REQUIRED)
set(plugin "$<TARGET_FILE:AdaptivePreintegratedVolume>")

add_test(NAME ParaView.PluginLoads
  COMMAND "${APV_PVBATCH}" "${CMAKE_CURRENT_SOURCE_DIR}/TestPluginLoads.py" "${plugin}" 1)
set_tests_properties(ParaView.PluginLoads PROPERTIES LABELS paraview TIMEOUT 120)

# Two ranks; the timeout turns a hang into a failure to investigate.
add_test(NAME ParaView.PluginLoadsMPI
  COMMAND "${APV_MPIEXEC}" --allow-run-as-root --oversubscribe -np 2
    "${APV_PVBATCH}" "${CMAKE_CURRENT_SOURCE_DIR}/TestPluginLoads.py" "${plugin}" 2)
set_tests_properties(ParaView.PluginLoadsMPI PROPERTIES LABELS "paraview;mpi" TIMEOUT 180)

# The patch files of the distributed tests' round trip (written by
# MPI.PatchFiles.np2.roundtrip): Debian's ParaView opens the collection
# and a single patch. 41 x 33 x 29 points cut into 10-cell patches: 4 x 4
# x 3 patches (VTK's split into two pieces cuts x at 20, a lattice plane)
# whose points, shared layers counted per patch, add up to (41 + 3) x
# (33 + 3) x (29 + 2).
add_test(NAME ParaView.ReadsPatchFiles
  COMMAND "${APV_PVBATCH}" "${CMAKE_CURRENT_SOURCE_DIR}/TestParaViewReadsPatches.py"
    "${PROJECT_BINARY_DIR}/Testing/Distributed/Temporary/patch-files/roundtrip.np2/volume.vtpd"
    49104)
set_tests_properties(ParaView.ReadsPatchFiles PROPERTIES LABELS paraview TIMEOUT 120
  FIXTURES_REQUIRED apv_patch_files)

# ---------------------------------------------------------------------------
# The plugin as ParaView users meet it: pvbatch scripts on 1 and 2
# processes, a plain VTK pipeline through the Python wrapping, client-server
# and the GUI. Images are compared with the command-line render of the same
# scene and with stored baselines (RunAndCompare.py): RMSE at most 2/255, as
# the issue asks, and no channel of any pixel off by more than 2/255. Measured
# on the engine scene: RMSE 0.001 (1 process) and 0.016 (2 processes, IceT
# compositing), largest difference 1/255. (With ParaView's default FXAA,
# which the scripts turn off, 2 processes gave RMSE 0.54 and up to 32/255.)
find_program(APV_PVPYTHON pvpython REQUIRED)
find_program(APV_PVSERVER pvserver REQUIRED)
find_program(APV_PARAVIEW paraview REQUIRED)
set(mpirun "${APV_MPIEXEC}" --allow-run-as-root --oversubscribe)
set(scripts "${PROJECT_SOURCE_DIR}/ParaView/Scripts")
set(out "${CMAKE_CURRENT_BINARY_DIR}/Temporary")
set(engine "${PROJECT_SOURCE_DIR}/Testing/Scenes/engine.json")
set(baselines "${PROJECT_SOURCE_DIR}/Data/Baseline")
set(compare "${APV_PVPYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/RunAndCompare.py"
  --max-rmse 2 --max-difference 2)
file(MAKE_DIRECTORY "${out}")
# The scripts find the plugin through APV_PLUGIN (else the build tree).
set(plugin_environment "APV_PLUGIN=${plugin}")

# The command-line render every ParaView path is compared with.
add_test(NAME ParaView.CommandLineReference
  COMMAND "$<TARGET_FILE:apvRenderVolume>" --scene-file "${engine}" --output "${out}/engine-cli")
set_tests_properties(ParaView.CommandLineReference PROPERTIES LABELS paraview TIMEOUT 120
  FIXTURES_SETUP apv_pv_reference)

foreach(np 1 2)
  add_test(NAME ParaView.RenderScene.np${np}
    COMMAND ${compare} --image "${out}/engine-np${np}.png"
      --reference "${out}/engine-cli.png" --reference "${baselines}/ParaViewRenderSceneEngine.png"
      --expect "processes: ${np}" --timeout 240 --
      ${mpirun} -np ${np} "${APV_PVBATCH}" "${scripts}/render_scene.py" "${engine}"
        --output "${out}/engine-np${np}")
  set_tests_properties(ParaView.RenderScene.np${np} PROPERTIES LABELS "paraview;mpi" TIMEOUT 300
    FIXTURES_REQUIRED apv_pv_reference ENVIRONMENT "${plugin_environment}")
endforeach()

# Lit (the engine's shaded variant): on 2 processes each block reads its
# gradients across the faces from its neighbours' ghost layers, and the
# image is the one-process pvbatch render's (not the command line's:
# ParaView lights with its light kit, the scene files with a headlight).
# At most 6/255 in a channel: a face sample adds a node to the shade's
# interpolation (MPI.Shading: up to 0.012); measured RMSE 0.07/255, max 4.
set(engine_shaded "${PROJECT_SOURCE_DIR}/Testing/Scenes/engine_shaded.json")
add_test(NAME ParaView.RenderScene.shaded.np1
  COMMAND ${compare} --image "${out}/engine-shaded-np1.png" --expect "processes: 1"
    --expect "gradients: evaluated" --timeout 240 --
    "${APV_PVBATCH}" "${scripts}/render_scene.py" "${engine_shaded}"
      --output "${out}/engine-shaded-np1")
set_tests_properties(ParaView.RenderScene.shaded.np1 PROPERTIES LABELS paraview TIMEOUT 300
  FIXTURES_SETUP apv_pv_shaded_reference ENVIRONMENT "${plugin_environment}")
add_test(NAME ParaView.RenderScene.shaded.np2
  COMMAND ${compare} --max-difference 6 --image "${out}/engine-shaded-np2.png"
    --reference "${out}/engine-shaded-np1.png" --expect "processes: 2"
    --expect "gradients: evaluated" --timeout 240 --
    ${mpirun} -np 2 "${APV_PVBATCH}" "${scripts}/render_scene.py" "${engine_shaded}"
      --output "${out}/engine-shaded-np2")
set_tests_properties(ParaView.RenderScene.shaded.np2 PROPERTIES LABELS "paraview;mpi" TIMEOUT 300
  FIXTURES_REQUIRED apv_pv_shaded_reference ENVIRONMENT "${plugin_environment}")

# Partition, write the patches, read them back (each process its own) and
# render: the same image as the whole volume's.
add_test(NAME ParaView.PartitionAndRender.np2
  COMMAND ${compare} --image "${out}/partitioned-np2.png" --reference "${out}/engine-cli.png"
    --expect "processes: 2" --expect "patches: 256" --timeout 240 --
    ${mpirun} -np 2 "${APV_PVBATCH}" "${scripts}/partition_and_render.py" "${engine}"
      --patches "${out}/partitioned/engine.patches.json" --output "${out}/partitioned-np2")
set_tests_properties(ParaView.PartitionAndRender.np2 PROPERTIES LABELS "paraview;mpi" TIMEOUT 300
  FIXTURES_REQUIRED apv_pv_reference FIXTURES_SETUP apv_pv_patches
  ENVIRONMENT "${plugin_environment}")
file(MAKE_DIRECTORY "${out}/partitioned")

# The CTH time series, resampled: three steps on two processes; the third
# against its baseline.
add_test(NAME ParaView.TimeSeries.np2
  COMMAND ${compare} --image "${out}/cth-np2_t2.png"
    --reference "${baselines}/ParaViewTimeSeriesCTH_t2.png"
    --expect "processes: 2" --expect "steps: 3" --timeout 240 --
    ${mpirun} -np 2 "${APV_PVBATCH}" "${scripts}/render_time_series.py"
      --data "${PROJECT_SOURCE_DIR}/../shared/data/vtk-classic/spcth/spcth.0"
      --steps 3 --dimensions 48 --size 256 256 --output "${out}/cth-np2")
set_tests_properties(ParaView.TimeSeries.np2 PROPERTIES LABELS "paraview;mpi" TIMEOUT 300
  ENVIRONMENT "${plugin_environment}")

# Plain VTK in pvpython (one process) and pvbatch --symmetric (two): the
# wrapped classes, the distributed frame against one process, progress.
add_test(NAME ParaView.PythonPipeline.np1
  COMMAND "${APV_PVPYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/TestPythonPipeline.py"
    "${APV_PYTHON_PATH}" 1 "${engine}")
set_tests_properties(ParaView.PythonPipeline.np1 PROPERTIES LABELS paraview TIMEOUT 120)
add_test(NAME ParaView.PythonPipeline.np2
  COMMAND ${mpirun} -np 2 "${APV_PVBATCH}" --symmetric
    "${CMAKE_CURRENT_SOURCE_DIR}/TestPythonPipeline.py" "${APV_PYTHON_PATH}" 2 "${engine}")
set_tests_properties(ParaView.PythonPipeline.np2 PROPERTIES LABELS "paraview;mpi" TIMEOUT 180)

# pvserver on 2 processes, this client on loopback.
add_test(NAME ParaView.ClientServer.np2
  COMMAND "${APV_PVPYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/TestClientServer.py"
    "${APV_MPIEXEC}" "${APV_PVSERVER}" "${engine}" "${out}/client-server.png"
    "${out}/engine-cli.png")
set_tests_properties(ParaView.ClientServer.np2 PROPERTIES LABELS "paraview;mpi" TIMEOUT 300
  FIXTURES_REQUIRED apv_pv_reference ENVIRONMENT "${plugin_environment}")

# The GUI's own menus and toolbars, played by QtTesting: the plugin
# auto-loaded from PV_PLUGIN_PATH, the source and the filter chosen from
# the menus, the representation from the toolbar. Playback fails if an
# entry is missing; any error the GUI logs fails the test.
add_test(NAME ParaView.GUIMenus
  COMMAND "${APV_PARAVIEW}" --dr "--test-script=${CMAKE_CURRENT_SOURCE_DIR}/GuiMenus.xml" --exit)
set_tests_properties(ParaView.GUIMenus PROPERTIES LABELS paraview TIMEOUT 180
  ENVIRONMENT "PV_PLUGIN_PATH=$<TARGET_FILE_DIR:AdaptivePreintegratedVolume>"
  PASS_REGULAR_EXPRESSION "Success = +true" FAIL_REGULAR_EXPRESSION "ERR\\|")

# The GUI under the test's X server.
add_test(NAME ParaView.GUI
  COMMAND "${APV_PVPYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/TestGUI.py" "${APV_PARAVIEW}"
    "${engine}" "${out}/gui.png" "${out}/engine-cli.png")
set_tests_properties(ParaView.GUI PROPERTIES LABELS paraview TIMEOUT 300
  FIXTURES_REQUIRED apv_pv_reference ENVIRONMENT "${plugin_environment}")

# The advanced options reach the mapper; LOD renders sample coarsely and
# the still render after them restores the chosen sampling.
add_test(NAME ParaView.RepresentationOptions
  COMMAND "${APV_PVPYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/TestRepresentationOptions.py"
    "${PROJECT_SOURCE_DIR}/Testing/Scenes/cranium.json" 0.95703125)
set_tests_properties(ParaView.RepresentationOptions PROPERTIES LABELS paraview TIMEOUT 180
  ENVIRONMENT "${plugin_environment}")

# Opaque geometry through a single-process volume: the rays stop at
# ParaView's depth buffer.
add_test(NAME ParaView.IntermixedGeometry
  COMMAND "${APV_PVBATCH}" "${CMAKE_CURRENT_SOURCE_DIR}/TestIntermixedGeometry.py" "${engine}")
set_tests_properties(ParaView.IntermixedGeometry PROPERTIES LABELS paraview TIMEOUT 180
  ENVIRONMENT "${plugin_environment}")

# Bad scene files under pvbatch on 2 processes: an error that names the
# problem, an exit code, and no hang (the timeout). The wrong-dims scene is
# the engine's with 120 slices instead of 128 (written at configure time,
# its data path adjusted). zfp codes blocks of 4 slices, so a count within
# the same blocks (125 to 127) decodes the same stream and cannot be told
# from the file; 120 needs fewer blocks than the file holds.
file(READ "${engine}" engine_text)
string(REPLACE "   128\n  ]" "   120\n  ]" bad_dims_text "${engine_text}")
string(REPLACE "../../../shared/" "../../../../shared/" bad_dims_text "${bad_dims_text}")
file(WRITE "${PROJECT_BINARY_DIR}/Testing/Scenes/engine-bad-dims.json" "${bad_dims_text}")
set(expect_error "${APV_PVPYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/ExpectError.py")
add_test(NAME ParaView.RenderScene.MissingScene
  COMMAND ${expect_error} "cannot read the scene file '[^']*no-such-scene.json'" 100 --
    ${mpirun} -np 2 "${APV_PVBATCH}" "${scripts}/render_scene.py"
      "${out}/no-such-scene.json" --output "${out}/missing")
set_tests_properties(ParaView.RenderScene.MissingScene PROPERTIES LABELS "paraview;mpi" TIMEOUT 120
  ENVIRONMENT "${plugin_environment}")
# The message is the plugin's reader's, on every process.
add_test(NAME ParaView.RenderScene.WrongDims
  COMMAND ${expect_error}
    "pvbatch.1.*vtkVolumeSceneReader.*engine_256x256x128_float8.zfp.*do not match the file" 100 --
    ${mpirun} -np 2 "${APV_PVBATCH}" "${scripts}/render_scene.py"
      "${PROJECT_BINARY_DIR}/Testing/Scenes/engine-bad-dims.json" --output "${out}/bad-dims")
set_tests_properties(ParaView.RenderScene.WrongDims PROPERTIES LABELS "paraview;mpi" TIMEOUT 120
  ENVIRONMENT "${plugin_environment}")

# The partitioner's scattered patches beside an opaque box: on 2 processes
# the same image as on 1 (measured RMSE 0.002/255, at most 1/255), the
# rays stopped at the box on both.
set(with_geometry "${CMAKE_CURRENT_SOURCE_DIR}/RenderVolumeWithGeometry.py" "${engine}"
  "${out}/partitioned/engine.patches.json")
add_test(NAME ParaView.VolumeWithGeometry.np1
  COMMAND "${APV_PVBATCH}" ${with_geometry} "${out}/with-geometry-np1.png")
set_tests_properties(ParaView.VolumeWithGeometry.np1 PROPERTIES LABELS paraview TIMEOUT 180
  FIXTURES_REQUIRED apv_pv_patches FIXTURES_SETUP apv_pv_with_geometry
  ENVIRONMENT "${plugin_environment}")
add_test(NAME ParaView.VolumeWithGeometry.np2
  COMMAND ${compare} --image "${out}/with-geometry-np2.png"
    --reference "${out}/with-geometry-np1.png" --expect "processes: 2"
    --expect "intermixed-geometry: 1" --timeout 240 --
    ${mpirun} -np 2 "${APV_PVBATCH}" ${with_geometry} "${out}/with-geometry-np2.png")
set_tests_properties(ParaView.VolumeWithGeometry.np2 PROPERTIES LABELS "paraview;mpi" TIMEOUT 300
  FIXTURES_REQUIRED apv_pv_with_geometry ENVIRONMENT "${plugin_environment}")
