# FindCSDP: CSDP (Debian's libsdp-dev), which ships no CMake or pkg-config file.
#
# Defines the imported target CSDP::CSDP (headers csdp/declarations.h and friends, libsdp, and the
# LAPACK and BLAS it calls). Installed with crest, so that find_package(crest) finds it too.
include(FindPackageHandleStandardArgs)
find_path(CSDP_INCLUDE_DIR csdp/declarations.h)
find_library(CSDP_LIBRARY sdp)
find_package(LAPACK QUIET)
find_package(BLAS QUIET)
find_package_handle_standard_args(CSDP REQUIRED_VARS CSDP_LIBRARY CSDP_INCLUDE_DIR LAPACK_FOUND BLAS_FOUND)
if(CSDP_FOUND AND NOT TARGET CSDP::CSDP)
  add_library(CSDP::CSDP UNKNOWN IMPORTED)
  set_target_properties(CSDP::CSDP PROPERTIES
    IMPORTED_LOCATION "${CSDP_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${CSDP_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES "LAPACK::LAPACK;BLAS::BLAS;m")
endif()
mark_as_advanced(CSDP_INCLUDE_DIR CSDP_LIBRARY)
