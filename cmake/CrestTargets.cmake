# crest_add_library(NAME <module> SOURCES ... [DEPS ...] [PRIVATE_DEPS ...])
#
# One target per module, exported as crest::<module>. Headers live next to their sources under
# components/ and are included as "<module dir>/<file>.hpp" (e.g. "crone/df/describing_function.hpp");
# they install under include/crest/ with the same relative paths.
function(crest_set_warnings target)
  target_compile_options(${target} PRIVATE
    $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast
                              -Wconversion -Wno-sign-conversion>)
  if(CREST_WARNINGS_AS_ERRORS)
    target_compile_options(${target} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Werror>)
    # GCC 12 at -O3 (a Release build) reports libstdc++'s own string concatenation as overlapping
    # memcpy (-Wrestrict, GCC bug 105329): a warning there, not an error.
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
      target_compile_options(${target} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Wno-error=restrict>)
    endif()
  endif()
endfunction()

function(crest_add_library)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;HEADERS;DEPS;PRIVATE_DEPS" ${ARGN})
  set(target crest_${ARG_NAME})
  if(ARG_SOURCES)
    add_library(${target} ${ARG_SOURCES})
    target_link_libraries(${target} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
    crest_set_warnings(${target})
    set(scope PUBLIC)
  else()
    add_library(${target} INTERFACE)
    target_link_libraries(${target} INTERFACE ${ARG_DEPS})
    set(scope INTERFACE)
  endif()
  add_library(crest::${ARG_NAME} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${ARG_NAME} OUTPUT_NAME crest_${ARG_NAME})
  target_include_directories(${target} ${scope}
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/components>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/crest>)
  foreach(header ${ARG_HEADERS})
    file(RELATIVE_PATH rel "${PROJECT_SOURCE_DIR}/components" "${CMAKE_CURRENT_SOURCE_DIR}/${header}")
    get_filename_component(dir "${rel}" DIRECTORY)
    install(FILES ${header} DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/crest/${dir}")
  endforeach()
  install(TARGETS ${target} EXPORT crestTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()

# crest_loop_executable(<target>)
#
# The loop's per-sample path is a dozen small functions in several files (the controller's
# cascade, the plant, the encoder's counts, the DAC, the stage's window), each called once a
# sample. The executables that run the loop flat out (crest: simulate, bench lockstep,
# experiment; bench_loop) link those files a second time, compiled for link-time optimisation
# (crest_loop_lto, components/CMakeLists.txt), which inlines across them: 945x real time against
# 874-891x without it in bench_loop SimulateLocal, pinned, one set of runs. The libraries, and whatever links them (the components' processes, a lab's
# driver), keep ordinary objects. The arithmetic is the same: no -ffast-math, and baseline x86-64
# has no FMA to contract into, so both compute the same bits (crest launch checks a lockstep run
# against crest simulate). GCC only, and not under a sanitizer.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CREST_SANITIZE STREQUAL "")
  set(CREST_LOOP_LTO ON)
endif()
function(crest_loop_executable target)
  if(CREST_LOOP_LTO)
    target_link_libraries(${target} PRIVATE crest_loop_lto)
    target_link_options(${target} PRIVATE -flto=auto)
  endif()
endfunction()
