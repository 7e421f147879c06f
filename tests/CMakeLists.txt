find_package(GTest REQUIRED)
include(GoogleTest)

# crest_add_test(<name> SOURCES ... LIBS ...): one gtest binary, its tests discovered into ctest.
# SERIAL: its tests run alone (wall-clock loops that a second test on 2 cores would starve).
function(crest_add_test name)
  cmake_parse_arguments(ARG "SERIAL" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} crest_test_support GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    CREST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    CREST_BINARY_DIR="${PROJECT_BINARY_DIR}"
    CREST_EXECUTABLE="$<TARGET_FILE:crest>"
    CREST_VERSION="${PROJECT_VERSION}")
  crest_set_warnings(${name})
  # A test that skips itself (GTEST_SKIP: e.g. no network namespaces here) shows as skipped, not passed.
  set(serial "")
  if(ARG_SERIAL)
    set(serial RUN_SERIAL TRUE)
  endif()
  # What crest bench realtime measured on this host (runtime::HostTimingFile) stays out of the
  # tests: they see an empty state folder unless they make their own.
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST PROPERTIES TIMEOUT 300 ${serial} SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]"
    ENVIRONMENT "CREST_STATE_DIR=${PROJECT_BINARY_DIR}/tests/no-host-timing")
endfunction()

add_library(crest_test_support support/alloc_counter.cpp support/measurement.cpp support/paper.cpp
            support/run_command.cpp support/runs.cpp)
target_include_directories(crest_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(crest_test_support PRIVATE CREST_EXECUTABLE="$<TARGET_FILE:crest>"
                           CREST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(crest_test_support PUBLIC crest::crone_core GTest::gtest)
crest_set_warnings(crest_test_support)

crest_add_test(common_test SOURCES unit/common/rounding_test.cpp unit/common/text_file_test.cpp
  LIBS crest::common)
crest_add_test(crone_core_test
  SOURCES unit/crone/core/zpk_test.cpp unit/crone/core/sections_test.cpp
          unit/crone/core/state_space_test.cpp unit/crone/core/frequency_data_test.cpp
  LIBS crest::crone_core)
crest_add_test(crone_df_test
  SOURCES unit/crone/df/describing_function_test.cpp unit/crone/df/reset_system_test.cpp
  LIBS crest::crone_df)
crest_add_test(crone_design_test
  SOURCES unit/crone/design/oustaloup_test.cpp unit/crone/design/crone1_test.cpp
          unit/crone/design/analysis_test.cpp
  LIBS crest::crone_design)
crest_add_test(crone_sim_test
  SOURCES unit/crone/sim/discrete_controller_test.cpp unit/crone/sim/harmonics_test.cpp
          unit/crone/sim/discrete_plant_test.cpp unit/crone/sim/loop_as_run_test.cpp
  LIBS crest::crone_sim)
crest_add_test(crone_stability_test
  SOURCES unit/crone/stability/sdp_test.cpp unit/crone/stability/closed_loop_test.cpp
          unit/crone/stability/certificate_test.cpp unit/crone/stability/frequency_domain_test.cpp
  LIBS crest::crone_stability)
crest_add_test(io_test
  SOURCES unit/io/design_config_test.cpp unit/io/controller_file_test.cpp unit/io/strict_yaml_test.cpp
          unit/io/record_test.cpp unit/io/design_from_data_test.cpp
          unit/io/element_file_test.cpp
  LIBS crest::io)
crest_add_test(crone_motion_test SOURCES unit/crone/motion/trajectory_test.cpp LIBS crest::crone_motion)
crest_add_test(cores_test SOURCES unit/components/cores_test.cpp
  LIBS crest::core_plant_emulator crest::core_encoder_acquisition crest::core_actuator_output
       crest::core_reset_controller crest::core_frequency_identifier)
crest_add_test(design_test
  SOURCES unit/design/verify_certificate_test.cpp unit/design/certifiable_range_test.cpp
  LIBS crest::design)
crest_add_test(studies_test
  SOURCES unit/studies/identification_test.cpp unit/studies/identify_test.cpp unit/studies/study_test.cpp
          unit/studies/feedforward_test.cpp unit/studies/loop_as_run_margins_test.cpp
  LIBS crest::studies)
# The config parsers under a seeded mutation loop (bounded iterations; CREST_FUZZ_ITERATIONS).
crest_add_test(config_fuzz_test SOURCES fuzz/config_fuzz_test.cpp LIBS crest::components crest::studies)
crest_add_test(experiments_test SOURCES unit/experiments/experiments_test.cpp LIBS crest::experiments)
crest_add_test(runtime_test SOURCES unit/runtime/deploy_test.cpp unit/runtime/host_test.cpp unit/runtime/supervisor_test.cpp
          unit/runtime/status_seal_test.cpp unit/runtime/deployment_digest_test.cpp LIBS crest::runtime crest::catalog)
crest_add_test(components_test SOURCES unit/components/components_test.cpp LIBS crest::components crest::studies)
# Driver libraries (devices/driver_plugin.hpp): a good one, one for another ABI version, and a
# shared library that is no driver at all.
add_library(crest_test_driver MODULE plugins/test_driver.cpp)
target_link_libraries(crest_test_driver PRIVATE crest::devices crest::core_plant_emulator)
add_library(crest_test_wrong_abi_driver MODULE plugins/test_driver.cpp)
target_compile_definitions(crest_test_wrong_abi_driver PRIVATE CREST_TEST_WRONG_ABI)
target_link_libraries(crest_test_wrong_abi_driver PRIVATE crest::devices crest::core_plant_emulator)
add_library(crest_test_not_a_driver MODULE support/paper.cpp)
target_include_directories(crest_test_not_a_driver PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(crest_test_not_a_driver PRIVATE crest::crone_core GTest::gtest)
crest_add_test(plot_test SOURCES unit/plot/plot_test.cpp LIBS crest::plot)
crest_add_test(scope_test SOURCES unit/scope/scope_test.cpp LIBS crest::scope)
crest_add_test(devices_test SOURCES unit/devices/driver_plugin_test.cpp LIBS crest::devices)
target_compile_definitions(devices_test PRIVATE
  CREST_TEST_DRIVER="$<TARGET_FILE:crest_test_driver>"
  CREST_TEST_WRONG_ABI_DRIVER="$<TARGET_FILE:crest_test_wrong_abi_driver>"
  CREST_TEST_NOT_A_DRIVER="$<TARGET_FILE:crest_test_not_a_driver>")
add_dependencies(devices_test crest_test_driver crest_test_wrong_abi_driver crest_test_not_a_driver)

crest_add_test(consistency_test
  SOURCES consistency/df_vs_simulation_test.cpp
  LIBS crest::crone_sim)
crest_add_test(transport_test
  SOURCES unit/transport/validation_test.cpp unit/transport/pubsub_test.cpp
          unit/transport/interop_test.cpp unit/transport/qos_files_test.cpp
  LIBS crest::transport)
crest_add_test(cli_test SOURCES cli/design_cli_test.cpp cli/stability_cli_test.cpp cli/bench_cli_test.cpp
          cli/ranges_cli_test.cpp
  LIBS nlohmann_json::nlohmann_json)
add_dependencies(cli_test crest)
# Multi-process: crest launch of the five components against crest simulate.
crest_add_test(system_test SOURCES system/lockstep_test.cpp system/identify_test.cpp system/experiment_test.cpp
          system/forged_controller_test.cpp system/certificate_scope_test.cpp
          system/data_loop_test.cpp
  LIBS nlohmann_json::nlohmann_json)
add_dependencies(system_test crest crest_test_driver crest_test_attacker)
target_compile_definitions(system_test PRIVATE CREST_TEST_DRIVER="$<TARGET_FILE:crest_test_driver>"
                           CREST_TEST_ATTACKER="$<TARGET_FILE:crest_test_attacker>")
# DDS-Security: crest security init and check, secured runs on both vendors, rogue participants.
crest_add_test(security_test SOURCES system/security_test.cpp LIBS nlohmann_json::nlohmann_json)
add_dependencies(security_test crest crest_test_attacker)
target_compile_definitions(security_test PRIVATE CREST_TEST_ATTACKER="$<TARGET_FILE:crest_test_attacker>")
crest_add_test(security_realtime_test SERIAL SOURCES system/security_realtime_test.cpp
  LIBS nlohmann_json::nlohmann_json)
add_dependencies(security_realtime_test crest)
# Realtime runs on the wall clock, one at a time.
crest_add_test(realtime_test SERIAL SOURCES system/deployments_test.cpp system/trust_test.cpp
          system/identify_realtime_test.cpp system/driver_stage_test.cpp
  LIBS nlohmann_json::nlohmann_json crest::crone_sim crest::runtime)
add_dependencies(realtime_test crest crest_test_attacker crest_test_driver)
# A participant outside every deployment, writing forged samples (system/trust_test.cpp).
add_executable(crest_test_attacker support/attacker.cpp)
target_link_libraries(crest_test_attacker PRIVATE crest::transport)
target_compile_definitions(crest_test_attacker PRIVATE CREST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
crest_set_warnings(crest_test_attacker)
target_compile_definitions(realtime_test PRIVATE CREST_TEST_ATTACKER="$<TARGET_FILE:crest_test_attacker>"
  CREST_TEST_DRIVER="$<TARGET_FILE:crest_test_driver>")

# Second opinions from an independent implementation (Debian's python3 with numpy and scipy).
find_program(CREST_DEBIAN_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(CREST_DEBIAN_PYTHON)
  add_test(NAME python_crosscheck.describing_function
           COMMAND ${CREST_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/consistency/python/df_crosscheck.py
                   $<TARGET_FILE:crest>)
  add_test(NAME python_crosscheck.linear_sos
           COMMAND ${CREST_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/consistency/python/sos_crosscheck.py
                   $<TARGET_FILE:crest> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/sos-crosscheck)
  # The README's MATLAB lines (tools/matlab/crest_csv.m, jsondecode, sosfilt) run by GNU Octave on
  # the same record and controller.json, and on an identification.
  find_program(CREST_OCTAVE octave-cli)
  if(CREST_OCTAVE)
    set_tests_properties(python_crosscheck.linear_sos PROPERTIES FIXTURES_SETUP linear_record)
    add_test(NAME octave.matlab_loading
             COMMAND ${CREST_OCTAVE} --no-gui --quiet --norc
                     ${CMAKE_CURRENT_SOURCE_DIR}/consistency/matlab/loading_check.m
                     $<TARGET_FILE:crest> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/sos-crosscheck
                     ${CMAKE_CURRENT_BINARY_DIR}/octave-loading)
    set_tests_properties(octave.matlab_loading PROPERTIES FIXTURES_REQUIRED linear_record)
  else()
    message(WARNING "octave-cli not found (tools/setup.sh installs it): the MATLAB loading test is left out")
  endif()
  add_test(NAME python_crosscheck.design
           COMMAND ${CREST_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/consistency/python/design_crosscheck.py
                   $<TARGET_FILE:crest> ${PROJECT_SOURCE_DIR}/deploy/designs/paper_table1.yaml)
endif()

# The live scope in a real browser: Debian's headless chromium driven through chromedriver
# (WebDriver, from the standard library of Debian's python3), against a lockstep run (domain 173).
add_test(NAME browser.scope
         COMMAND ${CREST_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/browser/scope_test.py
                 $<TARGET_FILE:crest> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/browser-scope)
# Alone: chromium's drawing takes both cores, which starves the wall-clock tests beside it (a
# secured monitor's handshakes missed their 1.5 s window beside it in one CI run).
set_tests_properties(browser.scope PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)

# find_package(crest) from separate projects against an installed copy: every target, and a driver
# library that the installed crest launch loads (package/run_package_test.cmake).
add_test(NAME package.find_package
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
                 -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/package/consumer
                 -DDRIVER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/package/driver
                 -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/package-test
                 -DGENERATOR=${CMAKE_GENERATOR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/package/run_package_test.cmake)
set_tests_properties(package.find_package PROPERTIES TIMEOUT 600)
