configure_file(version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/common/version.hpp @ONLY)
crest_add_library(NAME common SOURCES text_file.cpp
  HEADERS errors.hpp event_window.hpp format.hpp limits.hpp rounding.hpp text_file.hpp)
target_include_directories(crest_common PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/generated/common/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/crest/common)
