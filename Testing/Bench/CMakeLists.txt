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

# The partition study's simulator (Testing/Bench/bench_partition.py): the
# core's assignment applied to measured per-patch costs.
add_executable(apvSimulateAssignment apvSimulateAssignment.cxx)
target_link_libraries(apvSimulateAssignment PRIVATE apv_rendering_core apv_core_warnings)
