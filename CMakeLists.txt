cmake_minimum_required(VERSION 3.20)
project(drc VERSION 0.1 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DRC_WERROR "Treat warnings as errors (CI)" OFF)
option(DRC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DRC_NATIVE "Tune for this machine (-march=native)" ON)
option(DRC_BUILD_TESTS "Build the tests" ON)
option(DRC_BUILD_BENCH "Build the micro-benchmarks" ON)
option(DRC_FUZZ "Build the libFuzzer targets of tests/fuzz (clang++ only; tests/fuzz/run_fuzz.sh)" OFF)
option(DRC_PYTHON "Build the Python module drc (pybind11, for /usr/bin/python3) when pybind11 is found" ON)
option(DRC_MPI "Sort-last rendering on MPI: mpirun -np P drc render (Open MPI; harness/dist/mpi_render.hpp)" OFF)

add_compile_options(-Wall -Wextra)
if(DRC_WERROR)
  # GCC 12 reports false -Wmaybe-uninitialized and -Wrestrict inside libstdc++ (std::regex,
  # std::string) at -O2/-O3 and under the sanitizers: they stay warnings, everything else fails.
  add_compile_options(-Werror -Wno-error=maybe-uninitialized -Wno-error=restrict)
endif()
if(DRC_NATIVE AND NOT DRC_SANITIZE)
  add_compile_options(-march=native)
endif()
if(DRC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
# Numerical targets are never built with -ffast-math: the float kernels rely on IEEE semantics.
add_compile_options(-fno-fast-math)
# No contraction of a * b + c into FMA: GCC contracts by default, and where it does depends on how
# a loop was inlined, so the same accumulator (harness/core/projection.hpp) gave fr_ray and full_scan
# composite images one ulp apart. Kernels that share arithmetic must round the same way.
add_compile_options(-ffp-contract=off)

if(DRC_PYTHON)
  set(PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Interpreter the module is built for")
  find_package(pybind11 CONFIG QUIET)
  if(NOT pybind11_FOUND)
    message(STATUS "pybind11 not found: no Python module (apt-get install pybind11-dev python3-dev)")
  endif()
endif()

find_package(TBB REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)

# The harness rooms and the kernels (harness/CMakeLists.txt). drc run times cases through Google
# Benchmark.
find_package(benchmark REQUIRED)
add_subdirectory(harness)

file(GLOB DRC_CLI_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tools/cli/*.cpp)
list(FILTER DRC_CLI_SOURCES EXCLUDE REGEX "/tools/cli/render_mpi\\.cpp$")  # DRC_MPI only
add_executable(drc ${DRC_CLI_SOURCES})
target_link_libraries(drc PRIVATE drc_harness CLI11::CLI11)
if(DRC_MPI)
  # Only the drc binary links MPI; the harness library, the tests and the tools stay MPI-free.
  target_sources(drc PRIVATE ${PROJECT_SOURCE_DIR}/tools/cli/render_mpi.cpp)
  target_link_libraries(drc PRIVATE drc_dist)
  target_compile_definitions(drc PRIVATE DRC_MPI=1)
endif()

if(DRC_PYTHON AND pybind11_FOUND)
  add_subdirectory(python)
endif()

if(DRC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DRC_BUILD_BENCH AND benchmark_FOUND AND EXISTS ${PROJECT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
if(DRC_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
