# ParaView-side tests (label: paraview; under MPI also: mpi).
find_program(APV_PVBATCH pvbatch REQUIRED)
find_program(APV_MPIEXEC NAMES mpiexec REQUIRED)
set(plugin "$<TARGET_FILE:AdaptivePreintegratedVolume>")

add_test(NAME ParaView.PluginLoads
  COMMAND "${APV_PVBATCH}" "${CMAKE_CURRENT_SOURCE_DIR}/TestPluginLoads.py" "${plugin}")
set_tests_properties(ParaView.PluginLoads PROPERTIES LABELS paraview TIMEOUT 120)

# Two ranks; the timeout turns a hang into a failure to investigate.
add_test(NAME ParaView.PluginLoadsMPI
  COMMAND "${APV_MPIEXEC}" --allow-run-as-root --oversubscribe -np 2
    "${APV_PVBATCH}" "${CMAKE_CURRENT_SOURCE_DIR}/TestPluginLoads.py" "${plugin}")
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
