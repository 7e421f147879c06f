add_subdirectory(common)
add_subdirectory(crone)
add_subdirectory(io)
add_subdirectory(transport)
