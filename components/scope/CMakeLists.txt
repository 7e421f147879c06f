# The live scope (crest launch --scope, crest scope): a web server on civetweb with the page and
# Debian's Chart.js built in, fed from the telemetry topics, certifying tuning changes first.
# Debian's civetweb CMake package also names the civetweb server binary, which libcivetweb-dev does
# not install: the library is found directly.
find_library(CREST_CIVETWEB_LIBRARY civetweb)
find_path(CREST_CIVETWEB_INCLUDE civetweb.h)
if(NOT CREST_CIVETWEB_LIBRARY OR NOT CREST_CIVETWEB_INCLUDE)
  message(FATAL_ERROR "civetweb not found: install Debian's libcivetweb-dev (tools/setup.sh does)")
endif()
find_file(CREST_CHARTJS_FILE chart.min.js PATHS /usr/share/javascript/chart.js NO_DEFAULT_PATH)
if(NOT CREST_CHARTJS_FILE)
  message(FATAL_ERROR "chart.min.js not found: install Debian's libjs-chart.js (tools/setup.sh does)")
endif()
crest_add_library(NAME scope
  SOURCES scope_store.cpp tuner.cpp scope_server.cpp assets.cpp live_scope.cpp
  HEADERS scope_store.hpp tuner.hpp scope_server.hpp assets.hpp live_scope.hpp
  DEPS crest::studies crest::transport
  PRIVATE_DEPS civetweb)  # by name (-lcivetweb): the installed package names no absolute path
target_include_directories(crest_scope PRIVATE ${CREST_CIVETWEB_INCLUDE})
set(web ${CMAKE_CURRENT_SOURCE_DIR}/web)
set_source_files_properties(assets.cpp PROPERTIES
  COMPILE_DEFINITIONS "CREST_SCOPE_WEB_DIR=\"${web}\";CREST_CHARTJS_FILE=\"${CREST_CHARTJS_FILE}\""
  OBJECT_DEPENDS "${web}/index.html;${web}/scope.js;${CREST_CHARTJS_FILE}")
