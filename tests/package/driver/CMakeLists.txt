# A lab's driver, built out of tree against an installed crest: a shared library with an encoder
# and a DAC device that share one stage. Here the stage is the plant emulator's maths
# (crest::core_plant_emulator), so a run through this driver can be checked against crest simulate.
cmake_minimum_required(VERSION 3.22)
project(stage_io LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(crest REQUIRED)
add_library(stage_io MODULE stage_io.cpp)
target_link_libraries(stage_io PRIVATE crest::devices crest::core_plant_emulator)
