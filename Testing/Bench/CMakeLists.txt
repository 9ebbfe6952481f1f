# Benchmarks of the core (label: bench). They write their figures to files;
# they assert nothing about speed.
find_package(benchmark REQUIRED)
add_executable(apvCoreBench
  BenchPreintegration.cxx
  BenchSampler.cxx
)
target_link_libraries(apvCoreBench PRIVATE apv_rendering_core benchmark::benchmark_main apv_core_warnings)
