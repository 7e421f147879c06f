configure_file(version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/common/version.hpp @ONLY)
crest_add_library(NAME common HEADERS errors.hpp format.hpp limits.hpp rounding.hpp)
target_include_directories(crest_common INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/generated/common/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/crest/common)
