find_package(GTest REQUIRED)
include(GoogleTest)
file(GLOB DRC_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(drc_tests ${DRC_TEST_SOURCES})
target_link_libraries(drc_tests PRIVATE drc_harness GTest::gtest GTest::gtest_main)
gtest_discover_tests(drc_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# The CLI end to end: the exactly-once sweep as the user runs it.
add_test(NAME cli_verify_sweep COMMAND drc verify --directions 2000 --seed 7 --quiet)
add_test(NAME cli_run_interrupt_resume COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/run_interrupt.sh $<TARGET_FILE:drc>)
