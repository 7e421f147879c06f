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
