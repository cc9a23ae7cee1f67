cmake_minimum_required(VERSION 3.20)
project(baxter_guard VERSION 0.1.0 LANGUAGES CXX)

# PCLConfig resets policies, so cmake_policy(SET) cannot silence CMP0144/CMP0167 under CMake 4:
# the defaults have to be set before find_package(PCL) (docs/design.md).
set(CMAKE_POLICY_DEFAULT_CMP0144 NEW)
set(CMAKE_POLICY_DEFAULT_CMP0167 NEW)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(BAXTER_GUARD_BUILD_TESTS "Build the gtest suite (run by ctest)" OFF)
# Sanitized builds of the core and its gtests (make sanitize): address,undefined or thread. Every target
# is compiled and linked with -fsanitize=<list>; the Python module is not (the interpreter is not sanitized).
set(BAXTER_GUARD_SANITIZE "" CACHE STRING "Sanitizers for -fsanitize= (address,undefined or thread); empty: none")
if(BAXTER_GUARD_SANITIZE)
  if(SKBUILD)
    message(FATAL_ERROR "BAXTER_GUARD_SANITIZE builds the core and its gtests, not the Python module")
  endif()
  add_compile_options(-fsanitize=${BAXTER_GUARD_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${BAXTER_GUARD_SANITIZE})
endif()

include(cmake/Dependencies.cmake)

# The warnings every target of the project compiles with, errors included: linked PRIVATE by each.
add_library(baxter_guard_warnings INTERFACE)
target_compile_options(baxter_guard_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Werror)

add_subdirectory(cpp/baxter_guard)
if(SKBUILD)
  add_subdirectory(cpp/bindings)
endif()
if(BAXTER_GUARD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(cpp/tests)
endif()

# Robot data the package owns (skeleton definitions, test robots), shipped inside the wheel.
install(DIRECTORY urdf/ DESTINATION baxter_guard/urdf COMPONENT python)
