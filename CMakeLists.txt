cmake_minimum_required(VERSION 3.22)
# C is enabled because Cyclone's idlc_generate emits C sources.
project(crest VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(CREST_BUILD_TESTS "Build the test suite" ON)
option(CREST_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(CREST_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" ON)
# thread: a ThreadSanitizer build (tools/test.sh builds the runtime, transport and component tests
# this way in build-tsan/ and runs them).
set(CREST_SANITIZE "" CACHE STRING "Sanitizer for every crest target: empty or thread")
if(CREST_SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread -g)
  add_link_options(-fsanitize=thread)
elseif(NOT CREST_SANITIZE STREQUAL "")
  message(FATAL_ERROR "CREST_SANITIZE=${CREST_SANITIZE}: only thread (or empty) is supported")
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(CrestTargets)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)

add_subdirectory(components)
add_subdirectory(tools)

if(CREST_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# The installable CMake package: find_package(crest) gives crest::<module> targets.
include(CMakePackageConfigHelpers)
set(CREST_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/crest")
install(EXPORT crestTargets NAMESPACE crest:: DESTINATION "${CREST_INSTALL_CMAKEDIR}")
configure_package_config_file(cmake/crestConfig.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/crestConfig.cmake"
                              INSTALL_DESTINATION "${CREST_INSTALL_CMAKEDIR}")
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/crestConfigVersion.cmake"
                                 COMPATIBILITY SameMinorVersion)
# The deploy files, parameter files, design configs, QoS profiles and systemd units, as a tree: a
# lab copies share/crest/deploy and edits it (the relative paths inside it hold there too).
install(DIRECTORY deploy/ DESTINATION "${CMAKE_INSTALL_DATADIR}/crest/deploy")
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/crestConfig.cmake" cmake/FindCSDP.cmake
              "${CMAKE_CURRENT_BINARY_DIR}/crestConfigVersion.cmake"
        DESTINATION "${CREST_INSTALL_CMAKEDIR}")
