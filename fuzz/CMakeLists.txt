# The libFuzzer harness, built in the asan preset's tree (build-asan): `cmake --preset
# asan && cmake --build --preset fuzz`, then scripts/fuzz for a long run. The harness and api/ carry
# libFuzzer's coverage instrumentation (CMakeLists.txt, VIGIL_FUZZ); everything has ASan and UBSan;
# only the harness links libFuzzer itself.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "VIGIL_FUZZ needs clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}: use `cmake --preset asan`")
endif()

add_executable(vigil_fuzz_requests fuzz_requests.cpp)
target_link_libraries(vigil_fuzz_requests PRIVATE vigil_api)
target_compile_options(vigil_fuzz_requests PRIVATE -fsanitize=fuzzer)
target_link_options(vigil_fuzz_requests PRIVATE -fsanitize=fuzzer)

# The short run of CI: 60 s from the seed corpus (fuzz/corpus, read only; what it finds goes to a
# scratch corpus in the build tree, emptied first), failing on any crash, leak, sanitizer report or timeout.
# scripts/fuzz does the long run.
set(VIGIL_FUZZ_SECONDS 60 CACHE STRING "Seconds of the CTest fuzz run (label fuzz)")
add_test(NAME fuzz_requests
         COMMAND ${CMAKE_SOURCE_DIR}/scripts/fuzz --binary $<TARGET_FILE:vigil_fuzz_requests>
                 --seconds ${VIGIL_FUZZ_SECONDS} --fresh --corpus ${CMAKE_CURRENT_BINARY_DIR}/ctest-corpus
                 --artifacts ${CMAKE_CURRENT_BINARY_DIR}/ctest-artifacts)
set_tests_properties(fuzz_requests PROPERTIES LABELS fuzz TIMEOUT 600)
