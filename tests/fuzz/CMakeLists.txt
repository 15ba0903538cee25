# libFuzzer targets, one per parser (DRC_FUZZ=ON, clang only; tests/fuzz/run_fuzz.sh builds and
# runs them). They link the loader sources alone, instrumented, not the whole harness.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "DRC_FUZZ needs clang++ (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()
set(DRC_FUZZ_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
    -fno-omit-frame-pointer -g)
set(DRC_LOADER_SOURCES io/load_common io/load_nrrd io/load_nifti io/load_molecule io/load_pdb
    io/load_xyz io/load_raw io/atomic_file io/json_reader core/volume core/limits core/params
    scenes/scene)
list(TRANSFORM DRC_LOADER_SOURCES PREPEND ${PROJECT_SOURCE_DIR}/harness/)
list(TRANSFORM DRC_LOADER_SOURCES APPEND .cpp)
add_library(drc_fuzz_loaders STATIC ${DRC_LOADER_SOURCES})
target_include_directories(drc_fuzz_loaders PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(drc_fuzz_loaders PUBLIC ${DRC_FUZZ_FLAGS})
target_link_libraries(drc_fuzz_loaders PUBLIC fmt::fmt ZLIB::ZLIB nlohmann_json::nlohmann_json)
foreach(target nrrd nifti pdb xyz gzip)
  add_executable(fuzz_${target} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE drc_fuzz_loaders)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()

# The readers of results files (drc table) and of experiment configs (drc run): the code under
# test is compiled into the target, instrumented; what parse_config calls beyond it (the kernel
# registry, scenes, views) comes uninstrumented from the harness rooms.
add_executable(fuzz_results ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_results.cpp
               ${PROJECT_SOURCE_DIR}/harness/experiment/results_file.cpp)
target_link_libraries(fuzz_results PRIVATE drc_fuzz_loaders)
add_executable(fuzz_config ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_config.cpp
               ${PROJECT_SOURCE_DIR}/harness/experiment/config.cpp
               ${PROJECT_SOURCE_DIR}/harness/io/json_reader.cpp)
target_link_libraries(fuzz_config PRIVATE drc_experiment)
foreach(target results config)
  target_compile_options(fuzz_${target} PRIVATE ${DRC_FUZZ_FLAGS})
  target_include_directories(fuzz_${target} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
