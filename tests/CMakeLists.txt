find_package(GTest REQUIRED)
include(GoogleTest)

# Property sweeps shrink under the sanitizers (tests/sweep.hpp).
if(MECANUM_SANITIZE)
  add_compile_definitions(MECANUM_SANITIZED=1)
endif()

# One test binary per module keeps link times short and failures local.
function(mecanum_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
endfunction()

mecanum_test(test_core SOURCES test_angle.cpp test_frames.cpp LIBS mecanum_core)
target_sources(test_core PRIVATE test_expected.cpp)
mecanum_test(test_kinematics SOURCES test_mecanum.cpp LIBS mecanum_kinematics)
mecanum_test(test_control
  SOURCES test_legacy_convention.cpp test_marker_mount.cpp test_pose_controller.cpp test_estimator.cpp
  test_vehicle_truth.cpp
  LIBS mecanum_control)

# The firmware core must stay C++14 without the standard library: compile it so.
add_library(fw_core_cxx14_check OBJECT fw_core_cxx14_check.cpp)
set_target_properties(fw_core_cxx14_check PROPERTIES CXX_STANDARD 14)
target_compile_options(fw_core_cxx14_check PRIVATE -nostdinc++)
target_link_libraries(fw_core_cxx14_check PRIVATE mecanum_fw_core)
mecanum_test(test_trajectory
  SOURCES test_profile1d.cpp test_trajectory.cpp test_multipoint.cpp test_jerk_limited.cpp
  LIBS mecanum_trajectory)

# The CLI test talks to `mecanum serve` over HTTP with curl, as a user would.
find_program(MECANUM_CURL curl)
mecanum_require_test_tool(MECANUM_CURL "curl (the CLI test's HTTP client)" "curl")
add_test(NAME cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli.sh $<TARGET_FILE:mecanum>)
# Real time against sim-world (a 100 Hz loop, a radio link with a 0.3 s acknowledgement
# timeout): alone, so that a test saturating both cores cannot stall it.
set_tests_properties(cli PROPERTIES TIMEOUT 180 LABELS cli RUN_SERIAL TRUE)
mecanum_test(test_planning
  SOURCES test_scene.cpp test_cspace.cpp test_planners.cpp
  test_clearance.cpp
  LIBS mecanum_planning)
target_compile_definitions(test_planning PRIVATE MECANUM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

mecanum_test(test_firmware_core
  SOURCES firmware/test_fw_protocol.cpp firmware/test_fw_vehicle.cpp firmware/test_fw_sonar.cpp
  LIBS mecanum_fw_core)

# The real firmware ELF in simavr (needs the firmware target and libsimavr). The sanitizer build
# has no firmware (avr-g++ is not instrumented): the release build runs these.
if(NOT MECANUM_SANITIZE)
  if(MECANUM_FIRMWARE_ELF)
    set(MECANUM_HAVE_FIRMWARE TRUE)
  endif()
  mecanum_require_test_tool(MECANUM_HAVE_FIRMWARE "avr-g++ (the firmware build)" "gcc-avr avr-libc")
  find_package(PkgConfig)
  pkg_check_modules(SIMAVR QUIET IMPORTED_TARGET simavr)
  mecanum_require_test_tool(SIMAVR_FOUND "simavr (the firmware ELF in a simulated ATmega328P)"
    "simavr libsimavr-dev libelf-dev")
endif()
if(SIMAVR_FOUND AND MECANUM_FIRMWARE_ELF)
  add_executable(test_firmware_simavr firmware/test_fw_simavr.cpp)
  target_link_libraries(test_firmware_simavr PRIVATE PkgConfig::SIMAVR elf GTest::gtest GTest::gtest_main mecanum_fw_core mecanum_sim)
  target_compile_definitions(test_firmware_simavr PRIVATE MECANUM_FIRMWARE_ELF="${MECANUM_FIRMWARE_ELF}")
  add_dependencies(test_firmware_simavr firmware)
  gtest_discover_tests(test_firmware_simavr DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS simavr)
endif()

# Flash <= 16 KB and static RAM <= 1 KB, asserted on the built ELF.
if(MECANUM_FIRMWARE_ELF AND AVR_SIZE)
  add_test(NAME firmware_budget
    COMMAND ${CMAKE_COMMAND} -DAVR_SIZE=${AVR_SIZE} -DELF=${MECANUM_FIRMWARE_ELF}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/firmware/check_budget.cmake)
  set_tests_properties(firmware_budget PROPERTIES TIMEOUT 30 LABELS simavr)
endif()

# libFuzzer targets, each run for a bounded time in make test (seed corpora committed under
# tests/fuzz_seeds/ and tests/firmware/fuzz_seeds/; what the fuzzer finds grows build/fuzz-corpus/).
# Built with clang directly (the rest of the project is g++), ASan + UBSan, from the sources under
# test; the sanitizer build does not build them again.
if(NOT MECANUM_SANITIZE)
  find_program(CLANGXX clang++)
  if(CLANGXX)
    file(WRITE ${CMAKE_BINARY_DIR}/libfuzzer_probe.cpp
      "#include <cstddef>\n#include <cstdint>\nextern \"C\" int LLVMFuzzerTestOneInput(const uint8_t*, size_t) { return 0; }\n")
    execute_process(COMMAND ${CLANGXX} -fsanitize=fuzzer ${CMAKE_BINARY_DIR}/libfuzzer_probe.cpp
                            -o ${CMAKE_BINARY_DIR}/libfuzzer_probe
                    RESULT_VARIABLE LIBFUZZER_PROBE OUTPUT_QUIET ERROR_QUIET)
    if(LIBFUZZER_PROBE EQUAL 0)
      set(MECANUM_HAVE_LIBFUZZER TRUE)
    endif()
  endif()
  mecanum_require_test_tool(MECANUM_HAVE_LIBFUZZER "clang++ with libFuzzer (the fuzz tests)"
    "clang libclang-rt-14-dev")
endif()

# mecanum_fuzz(<name> STD <c++ std> SECONDS <s> MAX_LEN <bytes> SOURCES ... LIBS ... SEEDS <dirs>)
file(GLOB_RECURSE FUZZ_HEADERS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*.hpp
     ${PROJECT_SOURCE_DIR}/firmware/core/*.h)
function(mecanum_fuzz name)
  cmake_parse_arguments(F "" "STD;SECONDS;MAX_LEN" "SOURCES;LIBS;SEEDS" ${ARGN})
  set(bin ${CMAKE_BINARY_DIR}/bin/${name})
  add_custom_command(
    OUTPUT ${bin}
    COMMAND ${CLANGXX} -std=${F_STD} -O1 -g -fsanitize=fuzzer,address,undefined
            -fno-sanitize-recover=all -I${PROJECT_SOURCE_DIR}/src -I${PROJECT_SOURCE_DIR}/firmware/core
            ${F_SOURCES} ${F_LIBS} -o ${bin}
    DEPENDS ${F_SOURCES} ${FUZZ_HEADERS}
    COMMENT "Building the fuzzer ${name} (clang, libFuzzer)"
    VERBATIM)
  add_custom_target(${name} ALL DEPENDS ${bin})
  set(corpus ${CMAKE_BINARY_DIR}/fuzz-corpus/${name})
  list(JOIN F_SEEDS " " seeds)
  add_test(NAME ${name}
    COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1
            sh -c "mkdir -p ${corpus} && exec ${bin} -max_total_time=${F_SECONDS} -max_len=${F_MAX_LEN} -timeout=5 -rss_limit_mb=1024 -print_final_stats=1 -artifact_prefix=${CMAKE_BINARY_DIR}/${name}- ${corpus} ${seeds}")
  set_tests_properties(${name} PROPERTIES TIMEOUT 120 LABELS fuzz)
endfunction()

if(MECANUM_HAVE_LIBFUZZER)
  file(GLOB FW_CORE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/firmware/core/*.cpp)
  # The firmware core: radio garbage interleaved with control ticks.
  mecanum_fuzz(fuzz_fw_protocol STD c++14 SECONDS 20 MAX_LEN 256
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/firmware/fuzz_protocol.cpp ${FW_CORE_SOURCES}
    SEEDS ${CMAKE_CURRENT_SOURCE_DIR}/firmware/fuzz_seeds)
  # Scene files (YAML): limits checked before the work.
  mecanum_fuzz(fuzz_scene STD c++20 SECONDS 5 MAX_LEN 4096
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_scene.cpp ${PROJECT_SOURCE_DIR}/src/planning/scene.cpp
            ${PROJECT_SOURCE_DIR}/src/trajectory/profile1d.cpp ${PROJECT_SOURCE_DIR}/src/trajectory/motion_profile.cpp
    LIBS -lyaml-cpp -lfmt
    SEEDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_seeds/scene ${PROJECT_SOURCE_DIR}/scenes ${PROJECT_SOURCE_DIR}/bench/scenes)
  # The tracker's answers (status + JSON body).
  mecanum_fuzz(fuzz_tracker_answer STD c++20 SECONDS 5 MAX_LEN 2048
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_tracker_answer.cpp
            ${PROJECT_SOURCE_DIR}/src/io/tracker_answer.cpp
    LIBS -lfmt SEEDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_seeds/tracker)
  # One line from the vehicle (replies, status reports).
  mecanum_fuzz(fuzz_vehicle_reply STD c++20 SECONDS 5 MAX_LEN 256
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_vehicle_reply.cpp
            ${PROJECT_SOURCE_DIR}/src/io/vehicle_reply.cpp
    SEEDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_seeds/reply)
endif()

mecanum_test(test_sim SOURCES test_sim.cpp test_sonar_model.cpp test_sim_obstacles.cpp test_sim_sonars.cpp test_sonar_pin_bus.cpp
  LIBS mecanum_sim mecanum_vehicle_link)
target_compile_definitions(test_sim PRIVATE MECANUM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

mecanum_test(test_sim_world SOURCES test_sim_world.cpp LIBS mecanum_sim_server PkgConfig::CAIRO)
target_link_libraries(test_sim_world PRIVATE PkgConfig::HTTPLIB nlohmann_json::nlohmann_json)
mecanum_test(test_io SOURCES test_io.cpp LIBS mecanum_sim_server)

# The vehicle service on the simulated lab (engine, loop, faults) and its HTTP API.
mecanum_test(test_service SOURCES test_service.cpp LIBS mecanum_service mecanum_sim_backend fmt::fmt)
target_compile_definitions(test_service PRIVATE MECANUM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
mecanum_test(test_api SOURCES test_api.cpp LIBS mecanum_api mecanum_sim_backend PkgConfig::HTTPLIB)
target_compile_definitions(test_api PRIVATE MECANUM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
mecanum_test(test_vehicle_link SOURCES test_vehicle_link.cpp LIBS mecanum_io mecanum_sim mecanum_fw_core)
# The tracker client against real cpp-httplib servers (typed errors, latency, slow answers).
target_sources(test_io PRIVATE test_tracker_client.cpp)
target_link_libraries(test_io PRIVATE PkgConfig::HTTPLIB)
mecanum_test(test_engine SOURCES test_engine.cpp LIBS mecanum_service mecanum_sim_backend fmt::fmt)
target_compile_definitions(test_engine PRIVATE MECANUM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
mecanum_test(test_http_server SOURCES test_http_server.cpp LIBS mecanum_io)
target_link_libraries(test_http_server PRIVATE PkgConfig::HTTPLIB fmt::fmt nlohmann_json::nlohmann_json)
mecanum_test(test_online_trajectory SOURCES test_online_trajectory.cpp LIBS mecanum_trajectory)
# Start pose acquisition and the estimator's reflection / re-synchronisation sweeps.
target_sources(test_control PRIVATE test_pose_acquisition.cpp test_estimator_faults.cpp)

# The operator console in a real headless browser (docs/console.md): Debian's chromium driven by
# playwright-core from npm (pinned in tests/browser/package-lock.json, no browser download), against
# `mecanum serve --sim --speed 20` on loopback. Part of make test: a missing browser or node is a
# configure error, never a silently skipped test. The sanitizer build does not run it (it tests
# the console, not the C++).
if(NOT MECANUM_SANITIZE)
  find_program(MECANUM_CHROMIUM NAMES chromium PATHS /usr/bin NO_DEFAULT_PATH)
  find_program(MECANUM_NODE node)
  find_program(MECANUM_NPM npm)
  if(MECANUM_CHROMIUM AND MECANUM_NODE AND MECANUM_NPM)
    set(MECANUM_HAVE_BROWSER TRUE)
  endif()
  mecanum_require_test_tool(MECANUM_HAVE_BROWSER
    "chromium, node or npm (the console's browser test; chromium: ${MECANUM_CHROMIUM}, node: ${MECANUM_NODE}, npm: ${MECANUM_NPM})"
    "chromium nodejs npm")
endif()
if(MECANUM_HAVE_BROWSER)
  # npm ci only when node_modules is missing or the lock file changed (idempotent).
  add_test(NAME browser_npm_ci COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/browser/npm-ci.sh)
  set_tests_properties(browser_npm_ci PROPERTIES FIXTURES_SETUP browser_deps TIMEOUT 300 LABELS browser)
  add_test(NAME browser_console
    COMMAND ${MECANUM_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/console.test.mjs
            --bin $<TARGET_FILE:mecanum> --scene ${PROJECT_SOURCE_DIR}/scenes/demo-hall.yaml
            --out ${CMAKE_BINARY_DIR}/browser-test --chromium ${MECANUM_CHROMIUM})
  # Two servers, one at a time, each on its own port; chromium wants both cores while it runs.
  set_tests_properties(browser_console PROPERTIES FIXTURES_REQUIRED browser_deps TIMEOUT 180
    LABELS browser RUN_SERIAL TRUE)
endif()
# Counts heap allocations of repeated solves: replaces operator new/delete,
# so it is a binary of its own.
mecanum_test(test_planner_alloc SOURCES test_planner_alloc.cpp LIBS mecanum_planning)
target_compile_definitions(test_planner_alloc PRIVATE MECANUM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# VDA 5050 over MQTT against a real broker: a missing mosquitto is a configure error, not a skip.
find_program(MOSQUITTO_BIN mosquitto PATHS /usr/sbin /usr/local/sbin)
mecanum_require_test_tool(MOSQUITTO_BIN "mosquitto (the MQTT broker the VDA 5050 tests start)" "mosquitto")
if(MOSQUITTO_BIN)
  mecanum_test(test_vda5050 SOURCES test_vda5050.cpp LIBS mecanum_vda5050 mecanum_sim_backend fmt::fmt)
  target_compile_definitions(test_vda5050 PRIVATE MECANUM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MOSQUITTO_BIN="${MOSQUITTO_BIN}" MECANUM_BIN="$<TARGET_FILE:mecanum>")
  add_dependencies(test_vda5050 mecanum)
  # mecanum fleet-sim --bench as a fleet controller runs it: every order answered.
  mecanum_test(test_fleet_sim SOURCES test_fleet_sim.cpp LIBS fmt::fmt nlohmann_json::nlohmann_json)
  target_compile_definitions(test_fleet_sim PRIVATE MECANUM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MOSQUITTO_BIN="${MOSQUITTO_BIN}" MECANUM_BIN="$<TARGET_FILE:mecanum>")
  add_dependencies(test_fleet_sim mecanum)
endif()

# Processor in the loop: the real firmware ELF in simavr as the simulated vehicle.
if(MECANUM_PIL AND MECANUM_FIRMWARE_ELF)
  mecanum_test(test_pil SOURCES test_pil.cpp LIBS mecanum_sim mecanum_io mecanum_service mecanum_sim_backend fmt::fmt)
  target_compile_definitions(test_pil PRIVATE MECANUM_FIRMWARE_ELF="${MECANUM_FIRMWARE_ELF}" MECANUM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_pil firmware)
  add_test(NAME pil_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_pil_cli.sh
           $<TARGET_FILE:mecanum> ${MECANUM_FIRMWARE_ELF} ${PROJECT_SOURCE_DIR})
  set_tests_properties(pil_cli PROPERTIES TIMEOUT 180 LABELS simavr)
endif()

mecanum_test(test_safety SOURCES test_safety.cpp LIBS mecanum_safety)
mecanum_test(test_tracking SOURCES test_tracking.cpp LIBS mecanum_service mecanum_sim_backend fmt::fmt)
target_compile_definitions(test_tracking PRIVATE MECANUM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
mecanum_test(test_track_classification SOURCES test_track_classification.cpp
  LIBS mecanum_safety mecanum_sim)
mecanum_test(test_engine_safety SOURCES test_engine_safety.cpp
  LIBS mecanum_service mecanum_sim_backend fmt::fmt)
target_compile_definitions(test_engine_safety PRIVATE MECANUM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

mecanum_test(test_docking SOURCES test_docking.cpp LIBS mecanum_service mecanum_sim_backend fmt::fmt)
target_compile_definitions(test_docking PRIVATE MECANUM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
mecanum_test(test_plant_identification SOURCES test_plant_identification.cpp
  LIBS mecanum_service mecanum_sim_backend fmt::fmt)
target_compile_definitions(test_plant_identification PRIVATE MECANUM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
