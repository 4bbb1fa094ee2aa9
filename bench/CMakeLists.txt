# Google Benchmark micro-benchmarks: one bench_<layer>.cpp a layer, all in build/bin/omni_bench.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
if(bench_sources)
  add_executable(omni_bench ${bench_sources})
  omni_existing_layers(bench_layers)
  target_link_libraries(omni_bench PRIVATE ${bench_layers} benchmark::benchmark
                                           benchmark::benchmark_main omni_flags)
  target_compile_definitions(omni_bench PRIVATE OMNI_DATA_DIR="${CMAKE_SOURCE_DIR}/data")
endif()
