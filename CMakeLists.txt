cmake_minimum_required(VERSION 3.25)
project(mecanum VERSION 0.1.0 LANGUAGES CXX)

# Host code: C++20, warnings are errors everywhere.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(MECANUM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MECANUM_BENCH "Build the Google Benchmark suites" ON)
# `make test` runs every test: a missing test tool (simavr, clang/libFuzzer, OMPL, node/chromium,
# mosquitto, curl, gcc-avr) stops the configure instead of silently dropping its tests.
# Packagers who cannot install them turn this off; the affected tests are then skipped with a warning.
option(MECANUM_REQUIRE_TEST_TOOLS "A missing test tool is a configure error" ON)

# mecanum_require_test_tool(<found-variable> <what> <Debian packages>): configure error (or, with
# MECANUM_REQUIRE_TEST_TOOLS=OFF, a warning) unless the variable is true.
function(mecanum_require_test_tool found what packages)
  if(${found})
    return()
  endif()
  if(MECANUM_REQUIRE_TEST_TOOLS)
    message(FATAL_ERROR "${what} not found; the tests need it. Install the Debian package(s) "
      "'${packages}' (scripts/deps.sh installs all of them), or configure with "
      "-DMECANUM_REQUIRE_TEST_TOOLS=OFF to build without these tests.")
  endif()
  message(WARNING "${what} not found (Debian: ${packages}): its tests are NOT built "
    "(MECANUM_REQUIRE_TEST_TOOLS=OFF)")
endfunction()
option(MECANUM_PIL "Processor in the loop: the simulator can run the real AVR firmware in libsimavr" ON)

add_compile_options(-Wall -Wextra -Wpedantic -Werror)
if(MECANUM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
if(MECANUM_PIL)
  # A missing simavr is a configure error (scripts/deps.sh installs libsimavr-dev), not a silent skip.
  pkg_check_modules(SIMAVR REQUIRED IMPORTED_TARGET simavr)
endif()

add_subdirectory(src)
add_subdirectory(apps)
if(NOT MECANUM_SANITIZE)
  add_subdirectory(firmware)
endif()

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
if(MECANUM_BENCH AND NOT MECANUM_SANITIZE)
  add_subdirectory(bench)
endif()
