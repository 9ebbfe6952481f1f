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
