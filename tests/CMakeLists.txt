find_package(GTest REQUIRED)
include(GoogleTest)
file(GLOB DRC_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(drc_tests ${DRC_TEST_SOURCES})
target_link_libraries(drc_tests PRIVATE drc_harness GTest::gtest GTest::gtest_main)
gtest_discover_tests(drc_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# The CLI end to end: the exactly-once sweep as the user runs it.
add_test(NAME cli_verify_sweep COMMAND drc verify --directions 2000 --seed 7 --quiet)
add_test(NAME cli_run_interrupt_resume COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/run_interrupt.sh $<TARGET_FILE:drc>)
# The FR ray caster's CLI: clean refusals, a numpy-written raw volume whose JSON counters
# are recomputed from the spec, and `--ray` printing exactly the ray's span. Exit 77 = skipped.
add_test(NAME cli_errors COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_errors.sh $<TARGET_FILE:drc>)
add_test(NAME cli_raw_volume COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_raw_volume.sh $<TARGET_FILE:drc>)
add_test(NAME cli_print_ray COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_print_ray.sh $<TARGET_FILE:drc>)
# The README's config key list is the axis table's (drc run --explain).
add_test(NAME cli_readme_keys COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/readme_keys.sh $<TARGET_FILE:drc> ${PROJECT_SOURCE_DIR}/README.md)
# Renderer expectations: spacing, image formats by extension, cameras.
add_test(NAME cli_renderer COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/renderer.sh $<TARGET_FILE:drc> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_raw_volume cli_print_ray cli_renderer PROPERTIES SKIP_RETURN_CODE 77)
# Sharded sweeps: shard-and-merge == one run up to timings; bad shards and merges refused.
add_test(NAME cli_shard_merge COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/shard_merge.sh $<TARGET_FILE:drc>)
# Numbers you can trust: drc compare/table/export on known data, and every results file
# (committed, fresh, merged) against results/schema/results.schema.json.
add_test(NAME cli_compare_table_export COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/compare_table_export.sh $<TARGET_FILE:drc>)
# The peers report (tools/performance_peers.py) on a tiny sweep of its four kernels.
add_test(NAME cli_performance_peers COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/performance_peers.sh $<TARGET_FILE:drc> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_performance_peers PROPERTIES SKIP_RETURN_CODE 77)
# tools/performance.sh and tools/paper_table.sh: --help, and bad arguments refused before any work.
add_test(NAME cli_tool_help COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/tool_help.sh ${PROJECT_SOURCE_DIR})
# tools/regenerate_results.sh refuses bad arguments and a dirty tree before it measures anything.
add_test(NAME cli_regenerate_results COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/regenerate_results.sh ${PROJECT_SOURCE_DIR})
# The timed casts' software prefetches are in the object code (GCC once deleted fr_bits' slice
# prefetch silently: harness/core/prefetch.hpp). x86-64 only: it reads prefetcht0 instructions.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND CMAKE_OBJDUMP)
  add_test(NAME prefetch_codegen COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli/prefetch_codegen.py
           ${CMAKE_OBJDUMP} $<TARGET_FILE:drc>)
endif()
add_test(NAME results_schema COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/results_schema.sh $<TARGET_FILE:drc>)
# Bad input never costs data (issue 15): 200+ refusals over commands, files, outputs, configs and
# merge, a full disk, FIFOs, device nodes, concurrent runs and a 50-kill soak; bombs' peak memory
# (/usr/bin/time -v) and hang bounds checked (both relaxed in the sanitizer build).
add_test(NAME cli_bad_input COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/bad_input.sh $<TARGET_FILE:drc>)
if(DRC_SANITIZE)
  set_tests_properties(cli_bad_input PROPERTIES ENVIRONMENT DRC_SANITIZED=1 TIMEOUT 1800)
else()
  set_tests_properties(cli_bad_input PROPERTIES TIMEOUT 900)
endif()
# Sort-last MPI rendering: only in DRC_MPI builds, label mpi (ctest -L mpi).
if(DRC_MPI)
  add_test(NAME mpi_render COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/mpi_render.sh $<TARGET_FILE:drc>)
  set_tests_properties(mpi_render PROPERTIES LABELS mpi SKIP_RETURN_CODE 77 TIMEOUT 900 RUN_SERIAL TRUE)
endif()

# Loader tests run the drc binary for the end-to-end bad-input checks.
add_dependencies(drc_tests drc)
# Only on the files that read them (absolute paths on every command line would keep ccache from
# sharing objects between checkouts: tools/mutants.py's scratch tree).
set_property(SOURCE loaders_test.cpp hard_cases_test.cpp APPEND PROPERTY COMPILE_DEFINITIONS
             DRC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" DRC_CLI_PATH="$<TARGET_FILE:drc>")

# The fuzz targets, built with clang++ into their own dir and run about a minute in all
# (label fuzz; skipped without clang++; not in the sanitizer build, which they already are).
find_program(DRC_CLANGXX clang++)
if(DRC_CLANGXX AND NOT DRC_SANITIZE)
  add_test(NAME fuzz_loaders COMMAND bash ${PROJECT_SOURCE_DIR}/tests/fuzz/run_fuzz.sh 12)
  # COST: the longest test starts first (a clean clone has no timing history), so its clang
  # build overlaps the short tests instead of running alone at the end. cli_bad_input keeps its
  # place: its 1 s bound on each refusal is not for the busiest minutes of the run.
  set_tests_properties(fuzz_loaders PROPERTIES LABELS fuzz TIMEOUT 1200 SKIP_RETURN_CODE 77
                       ENVIRONMENT DRC_FUZZ_BUILD=${CMAKE_BINARY_DIR}/fuzz COST 20000)
endif()

# The Python module against the CLI (python/): every kernel, numpy in memory vs `drc render` on
# the same raw bytes; bad arrays and keywords; Ctrl-C in drc.run. Needs the module's build.
if(TARGET drc_python)
  add_test(NAME python_module COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/test_drc.py $<TARGET_FILE:drc>)
  set_tests_properties(python_module PROPERTIES ENVIRONMENT PYTHONPATH=${CMAKE_BINARY_DIR}/python TIMEOUT 600)
endif()
