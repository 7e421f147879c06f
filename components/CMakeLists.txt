add_subdirectory(common)
add_subdirectory(security)
add_subdirectory(transport)
add_subdirectory(crone)
add_subdirectory(io)
add_subdirectory(design)
add_subdirectory(runtime)

# The five components. Each has an I/O-free core with its parameters (core_<component>: no DDS,
# shared with crest simulate), the component class (component_<component>) and a small main
# (crest-<component>).
set(CREST_COMPONENTS plant_emulator encoder_acquisition reset_controller actuator_output frequency_identifier)
# Logical execution time at the stage (which command drives each tick) and the stage record's
# format: the plant emulator, a clocked DAC and crest simulate --replay decide with it.
crest_add_library(NAME stage SOURCES stage/stage_input.cpp HEADERS stage/stage_input.hpp DEPS crest::common)
crest_add_library(NAME core_plant_emulator
  SOURCES plant_emulator/emulator_core.cpp plant_emulator/emulator_params.cpp
  HEADERS plant_emulator/emulator_core.hpp plant_emulator/emulator_params.hpp
  DEPS crest::crone_sim crest::messages crest::stage
  PRIVATE_DEPS crest::io)
crest_add_library(NAME core_encoder_acquisition
  SOURCES encoder_acquisition/encoder_params.cpp
  HEADERS encoder_acquisition/encoder_core.hpp encoder_acquisition/encoder_params.hpp
  DEPS crest::common
  PRIVATE_DEPS crest::io)
crest_add_library(NAME core_actuator_output
  SOURCES actuator_output/actuator_core.cpp actuator_output/actuator_params.cpp
  HEADERS actuator_output/actuator_core.hpp actuator_output/actuator_params.hpp
  DEPS crest::common crest::messages
  PRIVATE_DEPS crest::io)
crest_add_library(NAME core_frequency_identifier
  SOURCES frequency_identifier/identifier_core.cpp frequency_identifier/identifier_params.cpp
  HEADERS frequency_identifier/identifier_core.hpp frequency_identifier/identifier_params.hpp
  DEPS crest::crone_identification crest::messages
  PRIVATE_DEPS crest::io)
crest_add_library(NAME core_reset_controller
  SOURCES reset_controller/controller_core.cpp reset_controller/controller_params.cpp
  HEADERS reset_controller/controller_core.hpp reset_controller/controller_params.hpp
  DEPS crest::crone_identification crest::crone_motion crest::design)
foreach(component ${CREST_COMPONENTS})
  crest_add_library(NAME component_${component}
    SOURCES ${component}/${component}.cpp
    HEADERS ${component}/${component}.hpp
    DEPS crest::runtime crest::core_${component})
endforeach()
# The encoder's and the actuator's device interfaces, their sim devices, the loader of driver
# libraries (devices/driver_plugin.hpp): what a lab's driver builds against; and the stage side of
# logical execution time for whatever drives the stage on its clock (devices/stage_output.hpp).
crest_add_library(NAME devices
  SOURCES devices/devices.cpp devices/stage_output.cpp
  HEADERS devices/encoder_device.hpp devices/actuator_device.hpp devices/driver_plugin.hpp
          devices/stage_output.hpp
  DEPS crest::runtime crest::core_encoder_acquisition crest::core_actuator_output crest::stage
  PRIVATE_DEPS ${CMAKE_DL_LIBS})
target_link_libraries(crest_component_encoder_acquisition PUBLIC crest::devices)
target_link_libraries(crest_component_actuator_output PUBLIC crest::devices)
target_link_libraries(crest_component_plant_emulator PUBLIC crest::devices)
# The controller bounds a live reference by the actuator's limit (CheckReferenceDrive).
target_link_libraries(crest_component_reset_controller PUBLIC crest::core_actuator_output)

# The declarations of every kind (no component code): what each executable routes by.
set(ports_headers)
foreach(component ${CREST_COMPONENTS})
  list(APPEND ports_headers ${component}/${component}_ports.hpp)
endforeach()
crest_add_library(NAME catalog SOURCES catalog/catalog.cpp HEADERS catalog/catalog.hpp ${ports_headers}
  DEPS crest::runtime)
crest_add_library(NAME components
  SOURCES registry/registry.cpp registry/launch.cpp
  HEADERS registry/registry.hpp registry/launch.hpp
  DEPS crest::component_plant_emulator crest::component_encoder_acquisition crest::component_reset_controller
       crest::component_actuator_output crest::component_frequency_identifier crest::catalog crest::studies)
# crest-<component>: one component's process, linked with that component alone.
foreach(component ${CREST_COMPONENTS})
  string(REPLACE "_" "-" exe ${component})
  add_executable(crest-${exe} ${component}/main.cpp)
  target_link_libraries(crest-${exe} PRIVATE crest::component_${component} crest::catalog)
  crest_set_warnings(crest-${exe})
  install(TARGETS crest-${exe} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endforeach()

add_subdirectory(studies)
add_subdirectory(scope)

# Figures for reports (gnuplot to SVG / PNG).
crest_add_library(NAME plot SOURCES plot/plot.cpp HEADERS plot/plot.hpp DEPS crest::common)
# The work behind crest's run commands: the paper's experiments (tracking, noise), identification
# runs, the report of a launched run, the transport ping-pong, and their figures. The command line
# only parses options, calls these and prints.
crest_add_library(NAME experiments
  SOURCES experiments/figures.cpp experiments/experiment.cpp experiments/tracking.cpp
          experiments/noise.cpp experiments/identify.cpp experiments/run_report.cpp
          experiments/pingpong.cpp
  HEADERS experiments/figures.hpp experiments/experiment.hpp experiments/identify.hpp
          experiments/run_report.hpp experiments/pingpong.hpp
  DEPS crest::components crest::studies crest::plot)

# The loop's per-sample path once more, for link-time optimisation into the executables that run
# it flat out (crest_loop_executable, cmake/CrestTargets.cmake). Objects named on the link line
# come before the libraries, so these define the symbols and the libraries' copies stay unused.
if(CREST_LOOP_LTO)
  add_library(crest_loop_lto OBJECT
    crone/sim/discrete_controller.cpp crone/sim/discrete_plant.cpp crone/identification/excitation.cpp
    stage/stage_input.cpp plant_emulator/emulator_core.cpp actuator_output/actuator_core.cpp
    reset_controller/controller_core.cpp studies/in_process_loop.cpp)
  target_link_libraries(crest_loop_lto PRIVATE crest::studies)
  target_compile_options(crest_loop_lto PRIVATE -flto=auto)
  crest_set_warnings(crest_loop_lto)
endif()
