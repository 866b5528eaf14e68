cmake_minimum_required(VERSION 3.25)
project(softcontact VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(SOFTCONTACT_WARNINGS_AS_ERRORS "Treat warnings as errors" OFF)
option(SOFTCONTACT_BUILD_RENDER "Build the off-screen renderer (needs OSMesa or EGL)" ON)

set(SOFTCONTACT_TOP_LEVEL OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(SOFTCONTACT_TOP_LEVEL ON)
endif()

add_library(softcontact_warnings INTERFACE)
target_compile_options(softcontact_warnings INTERFACE -Wall -Wextra -Wpedantic
  $<$<BOOL:${SOFTCONTACT_WARNINGS_AS_ERRORS}>:-Werror>)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

add_subdirectory(sim)
if(SOFTCONTACT_BUILD_RENDER AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/render/CMakeLists.txt)
  add_subdirectory(render)
endif()
add_subdirectory(app)

if(SOFTCONTACT_TOP_LEVEL)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()
