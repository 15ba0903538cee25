# The harness in rooms: one static library per folder, each linking only the rooms below it, so a
# layering mistake fails to build (an #include of a room that is not on the link line is refused
# by drc_check_layering below, a call into it fails to link).
#
#   core        view and FR arithmetic, screen, volume, frame, kernel interface, projections
#   scenes      built-in scenes and generators                                    -> core
#   io          loaders, volume sources, resampling, images, strict JSON reader   -> scenes core
#   render      the parallel cast and the image stages                            -> core
#   verify      verifiers, exact traversal, ground truth, metrics, hard cases     -> render io kernels
#   experiment  configs, sweeps, runner, records, shards                          -> verify io render
#   dist        sort-last MPI rendering (DRC_MPI builds only, linked into drc)    -> verify io render
#
# kernels/ (drc_kernels) links only core: a kernel cannot include a loader, the verifier or JSON.

function(drc_room name)
  cmake_parse_arguments(R "" "" "DEPS;LIBS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  add_library(drc_${name} STATIC ${sources})
  target_include_directories(drc_${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(drc_${name} PUBLIC ${R_DEPS} ${R_LIBS})
  set(allowed ${name})
  foreach(dep ${R_DEPS})
    string(REPLACE "drc_" "" dep_name "${dep}")
    list(APPEND allowed ${dep_name})
    get_property(dep_allowed GLOBAL PROPERTY DRC_ROOM_ALLOWED_${dep_name})
    list(APPEND allowed ${dep_allowed})
  endforeach()
  list(REMOVE_DUPLICATES allowed)
  set_property(GLOBAL PROPERTY DRC_ROOM_ALLOWED_${name} ${allowed})
  drc_check_layering(${name} "${allowed}")
endfunction()

# Every '#include "harness/ROOM/..."' or '"kernels/..."' of a room must name a room on its link line.
function(drc_check_layering name allowed)
  file(GLOB_RECURSE files ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.hpp ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  if(name STREQUAL "kernels")
    file(GLOB files ${PROJECT_SOURCE_DIR}/kernels/*.hpp ${PROJECT_SOURCE_DIR}/kernels/*.cpp)
  endif()
  foreach(f ${files})
    file(STRINGS ${f} includes REGEX "^#include \"(harness/[a-z]+|kernels)/")
    foreach(line ${includes})
      string(REGEX MATCH "\"(harness/([a-z]+)|(kernels))/" _ "${line}")
      set(room "${CMAKE_MATCH_2}${CMAKE_MATCH_3}")
      list(FIND allowed ${room} found)
      if(found EQUAL -1)
        message(FATAL_ERROR "layering: ${f} includes ${line} but room '${name}' may use only: ${allowed}")
      endif()
    endforeach()
  endforeach()
endfunction()

drc_room(core LIBS TBB::tbb fmt::fmt)
drc_room(scenes DEPS drc_core)
drc_room(io DEPS drc_scenes drc_core LIBS PNG::PNG ZLIB::ZLIB nlohmann_json::nlohmann_json)
# Optional image and volume formats, found at configure time like VolPack (setup.sh installs them):
# OpenEXR for .exr images.
find_package(OpenEXR CONFIG QUIET)
if(OpenEXR_FOUND)
  message(STATUS "OpenEXR found: ${OpenEXR_VERSION} (.exr images)")
  target_link_libraries(drc_io PRIVATE OpenEXR::OpenEXR)
  target_compile_definitions(drc_io PRIVATE DRC_HAVE_OPENEXR)
else()
  message(STATUS "OpenEXR not found: no .exr images (apt-get install libopenexr-dev)")
endif()
# OpenVDB for .vdb volumes: found by header and library like VolPack (its FindOpenVDB.cmake needs
# boost_iostreams' CMake files, which Debian's libopenvdb-dev does not pull in).
find_path(OPENVDB_INCLUDE_DIR openvdb/openvdb.h)
find_library(OPENVDB_LIBRARY openvdb)
if(OPENVDB_INCLUDE_DIR AND OPENVDB_LIBRARY AND TARGET Imath::Imath)
  message(STATUS "OpenVDB found: ${OPENVDB_LIBRARY} (.vdb volumes)")
  target_include_directories(drc_io SYSTEM PRIVATE ${OPENVDB_INCLUDE_DIR})
  target_link_libraries(drc_io PRIVATE ${OPENVDB_LIBRARY} Imath::Imath TBB::tbb)
  target_compile_definitions(drc_io PRIVATE DRC_HAVE_OPENVDB)
else()
  message(STATUS "OpenVDB not found: no .vdb volumes (apt-get install libopenvdb-dev)")
endif()
# GDCM for DICOM series.
find_package(GDCM CONFIG QUIET)
if(GDCM_FOUND AND TARGET gdcmMSFF)
  message(STATUS "GDCM found: ${GDCM_VERSION} (DICOM series)")
  target_include_directories(drc_io SYSTEM PRIVATE ${GDCM_INCLUDE_DIRS})
  target_link_libraries(drc_io PRIVATE gdcmMSFF)
  target_compile_definitions(drc_io PRIVATE DRC_HAVE_GDCM)
else()
  message(STATUS "GDCM not found: no DICOM series (apt-get install libgdcm-dev)")
endif()

# kernels/: one file per kernel and the registry. The peer renderers (kernels/volpack.cpp,
# kernels/openvdb.cpp) are optional: each is built only when its library is found.
file(GLOB DRC_KERNEL_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/kernels/*.cpp)
find_path(VOLPACK_INCLUDE_DIR volpack.h)
find_library(VOLPACK_LIBRARY volpack)
if(VOLPACK_INCLUDE_DIR AND VOLPACK_LIBRARY)
  message(STATUS "VolPack found: ${VOLPACK_LIBRARY} (kernel volpack)")
  set(DRC_HAVE_VOLPACK ON)
else()
  message(STATUS "VolPack not found: no kernel volpack (apt-get install libvolpack1-dev)")
  list(FILTER DRC_KERNEL_SOURCES EXCLUDE REGEX "/kernels/volpack\\.cpp$")
endif()
find_path(OPENVDB_INCLUDE_DIR openvdb/tools/RayIntersector.h)
find_library(OPENVDB_LIBRARY openvdb)
if(OPENVDB_INCLUDE_DIR AND OPENVDB_LIBRARY)
  message(STATUS "OpenVDB found: ${OPENVDB_LIBRARY} (kernel openvdb)")
  set(DRC_HAVE_OPENVDB ON)
else()
  message(STATUS "OpenVDB not found: no kernel openvdb (apt-get install libopenvdb-dev)")
  list(FILTER DRC_KERNEL_SOURCES EXCLUDE REGEX "/kernels/openvdb\\.cpp$")
endif()
add_library(drc_kernels STATIC ${DRC_KERNEL_SOURCES})
target_link_libraries(drc_kernels PUBLIC drc_core)
# The optional peer renderers' headers, libraries and switches, for a target compiling kernels/.
function(drc_link_peers target)
  foreach(peer VOLPACK OPENVDB)
    if(DRC_HAVE_${peer})
      target_compile_definitions(${target} PUBLIC DRC_HAVE_${peer})
      target_include_directories(${target} SYSTEM PRIVATE ${${peer}_INCLUDE_DIR})
      target_link_libraries(${target} PUBLIC ${${peer}_LIBRARY})
    endif()
  endforeach()
endfunction()
drc_link_peers(drc_kernels)
set_property(GLOBAL PROPERTY DRC_ROOM_ALLOWED_kernels kernels core)
drc_check_layering(kernels "kernels;core")

drc_room(render DEPS drc_core LIBS nlohmann_json::nlohmann_json)
# The image stages' normal loop vectorizes only where sqrt need not set errno (nothing reads it).
set_property(SOURCE render/stages.cpp APPEND PROPERTY COMPILE_OPTIONS -fno-math-errno)
drc_room(verify DEPS drc_render drc_io drc_kernels LIBS gmpxx gmp)
drc_room(experiment DEPS drc_verify drc_io drc_render LIBS benchmark::benchmark)

string(TOUPPER "${CMAKE_BUILD_TYPE}" DRC_BUILD_TYPE_UPPER)
get_directory_property(DRC_COMPILE_OPTIONS COMPILE_OPTIONS)
string(REPLACE ";" " " DRC_COMPILE_OPTIONS "${DRC_COMPILE_OPTIONS}")
set(DRC_CXX_FLAGS_STRING "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${DRC_BUILD_TYPE_UPPER}} ${DRC_COMPILE_OPTIONS}")
foreach(room verify experiment)
  target_compile_definitions(drc_${room} PRIVATE DRC_CXX_FLAGS="${DRC_CXX_FLAGS_STRING}")
endforeach()
# The source dir (provenance.cpp reads git there) is defined for the files that read it alone: an
# absolute path on every command line would make each checkout's objects differ, and ccache could
# not share them between trees (tools/mutants.py builds a scratch copy of the tree).
set_property(SOURCE experiment/runner.cpp experiment/provenance.cpp APPEND PROPERTY COMPILE_DEFINITIONS
             DRC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Everything above the rooms (the CLI, tests, benchmarks) links the top room.
add_library(drc_harness INTERFACE)
target_link_libraries(drc_harness INTERFACE drc_experiment Threads::Threads)

if(DRC_MPI)
  # Only the drc binary links MPI; the harness rooms, the tests and the tools stay MPI-free.
  find_package(MPI REQUIRED COMPONENTS CXX)
  drc_room(dist DEPS drc_verify drc_io drc_render LIBS MPI::MPI_CXX)
endif()

# A position-independent copy of the rooms for the Python module (python/), which links them into
# a shared object; the executables keep their own (PIE) objects, so neither build's code or flags
# change the other's. Built only with the module.
if(DRC_PYTHON AND pybind11_FOUND)
  set(pic_sources ${DRC_KERNEL_SOURCES})
  foreach(room core scenes io render verify experiment)
    file(GLOB room_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${room}/*.cpp)
    list(APPEND pic_sources ${room_sources})
  endforeach()
  add_library(drc_harness_pic STATIC ${pic_sources})
  set_target_properties(drc_harness_pic PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_include_directories(drc_harness_pic PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(drc_harness_pic PUBLIC TBB::tbb fmt::fmt nlohmann_json::nlohmann_json
                        PNG::PNG ZLIB::ZLIB gmpxx gmp benchmark::benchmark Threads::Threads)
  target_compile_definitions(drc_harness_pic PRIVATE DRC_CXX_FLAGS="${DRC_CXX_FLAGS_STRING}")
  drc_link_peers(drc_harness_pic)
endif()
