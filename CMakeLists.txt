cmake_minimum_required(VERSION 3.22)
project(vigil VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VIGIL_BUILD_TESTS "Build the Catch2 test suite" ON)
option(VIGIL_BUILD_BENCH "Build the benchmark programs" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(NLopt REQUIRED)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
# The models' hot loops gain ~10% from -O3; nothing reads errno after a math call, so libm may
# inline exp/log/pow without setting it.
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
add_compile_options(-fno-math-errno)

# core/: the science. No HTTP, no JSON.
file(GLOB VIGIL_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/core/*.cpp)
add_library(vigil_core STATIC ${VIGIL_CORE_SOURCES})
target_include_directories(vigil_core PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(vigil_core PUBLIC Eigen3::Eigen SUNDIALS::cvode SUNDIALS::nvecserial
                                        SUNDIALS::sunlinsoldense SUNDIALS::sunmatrixdense
                                        NLopt::nlopt)

# api/: JSON <-> core types, validation, rendering. Shared by the CLI and (later) the HTTP server.
file(GLOB VIGIL_API_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/api/*.cpp)
add_library(vigil_api STATIC ${VIGIL_API_SOURCES})
target_link_libraries(vigil_api PUBLIC vigil_core nlohmann_json::nlohmann_json)

# server/: the `vigil` binary and its subcommands.
file(GLOB VIGIL_SERVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/server/*.cpp)
add_executable(vigil ${VIGIL_SERVER_SOURCES})
target_link_libraries(vigil PRIVATE vigil_api CLI11::CLI11)
target_compile_definitions(vigil PRIVATE VIGIL_VERSION="${PROJECT_VERSION}")

if(VIGIL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(VIGIL_BUILD_BENCH)
  add_subdirectory(bench)
endif()
