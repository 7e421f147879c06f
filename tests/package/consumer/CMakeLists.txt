# A user project that finds an installed crest and designs the paper's controller with it.
cmake_minimum_required(VERSION 3.22)
project(crest_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(crest REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE crest::crone_design)
