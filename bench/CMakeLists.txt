# drc_bench: Google Benchmark micro-benchmarks of the FR inner loops, the frame cost of the FR
# kernels side by side, and the machine's streaming-read bound (bench/drc_bench.cpp).
file(GLOB DRC_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(drc_bench ${DRC_BENCH_SOURCES})
target_link_libraries(drc_bench PRIVATE drc_harness benchmark::benchmark)
# bench/fr_bits_bench.cpp and bench/stages_bench.cpp read the MRI head of
# configs/volumes/brainsmall.nhdr.
target_compile_definitions(drc_bench PRIVATE DRC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
