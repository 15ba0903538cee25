# libFuzzer targets, one per parser (DRC_FUZZ=ON, clang only; tests/fuzz/run_fuzz.sh builds and
# runs them). They link the loader sources alone, instrumented, not the whole harness.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "DRC_FUZZ needs clang++ (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()
set(DRC_FUZZ_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
    -fno-omit-frame-pointer -g)
set(DRC_LOADER_SOURCES load_common load_nrrd load_nifti load_molecule load_pdb load_xyz load_raw
    volume scene)
list(TRANSFORM DRC_LOADER_SOURCES PREPEND ${PROJECT_SOURCE_DIR}/harness/)
list(TRANSFORM DRC_LOADER_SOURCES APPEND .cpp)
add_library(drc_fuzz_loaders STATIC ${DRC_LOADER_SOURCES})
target_include_directories(drc_fuzz_loaders PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(drc_fuzz_loaders PUBLIC ${DRC_FUZZ_FLAGS})
target_link_libraries(drc_fuzz_loaders PUBLIC fmt::fmt ZLIB::ZLIB)
foreach(target nrrd nifti pdb xyz gzip)
  add_executable(fuzz_${target} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE drc_fuzz_loaders)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
