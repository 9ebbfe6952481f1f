# Benchmarks of the core (label: bench). They write their figures to files;
# they assert nothing about speed.
find_package(benchmark REQUIRED)
add_executable(apvCoreBench
  BenchPreintegration.cxx
  BenchSampler.cxx
  BenchPartition.cxx
)
target_link_libraries(apvCoreBench PRIVATE apv_rendering_core benchmark::benchmark_main apv_core_warnings)

# A short run in the suite, so the benchmark keeps working; its figures go to
# ${PROJECT_BINARY_DIR}/bench/core.json. Longer runs: see README.
add_test(NAME Bench.Core
  COMMAND apvCoreBench --benchmark_min_time=0.05
    --benchmark_out=${PROJECT_BINARY_DIR}/bench/core.json --benchmark_out_format=json)
set_tests_properties(Bench.Core PROPERTIES LABELS bench TIMEOUT 600)

# The Python scripts' atomic result files (atomic_write.py): what each helper
# writes, a folder that is a file, and writes cut short by a 1 KiB file size
# limit (EFBIG, as on a full disk). Needs nothing built.
add_test(NAME Bench.AtomicWrites
  COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/test_atomic_write.py")
set_tests_properties(Bench.AtomicWrites PROPERTIES LABELS bench TIMEOUT 120)

# The partition study's simulator (Testing/Bench/bench_partition.py): the
# core's assignment applied to measured per-patch costs.
add_executable(apvSimulateAssignment apvSimulateAssignment.cxx)
target_link_libraries(apvSimulateAssignment PRIVATE apv_rendering_core apv_core_warnings)
