# The Python module `drc` for the system interpreter /usr/bin/python3: the package drc/ (pure
# Python) copied next to its compiled part drc/_core, in ${CMAKE_BINARY_DIR}/python, so
# PYTHONPATH=<build>/python /usr/bin/python3 -c "import drc" works from the build tree.
pybind11_add_module(drc_python module.cpp)
set_target_properties(drc_python PROPERTIES OUTPUT_NAME _core
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/drc)
# The rooms' position-independent copy (harness/CMakeLists.txt); their symbols stay local.
target_link_libraries(drc_python PRIVATE drc_harness_pic)
target_link_options(drc_python PRIVATE -Wl,--exclude-libs,ALL)
file(GLOB DRC_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/drc/*.py)
foreach(f ${DRC_PYTHON_SOURCES})
  get_filename_component(name ${f} NAME)
  configure_file(${f} ${CMAKE_BINARY_DIR}/python/drc/${name} COPYONLY)
endforeach()
