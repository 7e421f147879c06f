add_subdirectory(common)
add_subdirectory(crone)
add_subdirectory(io)
add_subdirectory(transport)
add_subdirectory(loop)
add_subdirectory(runtime)

# The five components: a class each (one library) and a small main each (one executable).
set(CREST_COMPONENTS plant_emulator encoder_acquisition reset_controller actuator_output frequency_identifier)
set(device_header_encoder_acquisition encoder_acquisition/encoder_device.hpp)
set(device_header_actuator_output actuator_output/actuator_device.hpp)
foreach(component ${CREST_COMPONENTS})
  crest_add_library(NAME component_${component}
    SOURCES ${component}/${component}.cpp
    HEADERS ${component}/${component}.hpp ${device_header_${component}}
    DEPS crest::runtime crest::loop)
endforeach()
crest_add_library(NAME components
  SOURCES registry/registry.cpp
  HEADERS registry/registry.hpp
  DEPS crest::component_plant_emulator crest::component_encoder_acquisition crest::component_reset_controller
       crest::component_actuator_output crest::component_frequency_identifier CLI11::CLI11)
foreach(component ${CREST_COMPONENTS})
  string(REPLACE "_" "-" exe ${component})
  add_executable(crest-${exe} ${component}/main.cpp)
  target_link_libraries(crest-${exe} PRIVATE crest::components)
  crest_set_warnings(crest-${exe})
  install(TARGETS crest-${exe} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endforeach()
