add_subdirectory(common)
add_subdirectory(crone)
add_subdirectory(io)
