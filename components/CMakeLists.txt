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
# The declarations of every kind (no component code): what each executable routes by.
set(ports_headers)
foreach(component ${CREST_COMPONENTS})
  list(APPEND ports_headers ${component}/${component}_ports.hpp)
endforeach()
crest_add_library(NAME catalog SOURCES catalog/catalog.cpp HEADERS catalog/catalog.hpp ${ports_headers}
  DEPS crest::runtime)
crest_add_library(NAME components
  SOURCES registry/registry.cpp
  HEADERS registry/registry.hpp
  DEPS crest::component_plant_emulator crest::component_encoder_acquisition crest::component_reset_controller
       crest::component_actuator_output crest::component_frequency_identifier crest::catalog)
# crest-<component>: one component's process, linked with that component alone.
foreach(component ${CREST_COMPONENTS})
  string(REPLACE "_" "-" exe ${component})
  add_executable(crest-${exe} ${component}/main.cpp)
  target_link_libraries(crest-${exe} PRIVATE crest::component_${component} crest::catalog)
  crest_set_warnings(crest-${exe})
  install(TARGETS crest-${exe} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endforeach()
