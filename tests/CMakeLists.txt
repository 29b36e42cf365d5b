find_package(Catch2 2 REQUIRED)
include(Catch)

file(GLOB VIGIL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(vigil_tests main.cpp ${VIGIL_TEST_SOURCES})
target_link_libraries(vigil_tests PRIVATE vigil_api Catch2::Catch2)
# Tests that run the real binary find it here.
target_compile_definitions(vigil_tests PRIVATE VIGIL_BINARY="$<TARGET_FILE:vigil>"
                                               VIGIL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(vigil_tests vigil)
catch_discover_tests(vigil_tests)
