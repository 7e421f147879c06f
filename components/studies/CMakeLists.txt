# The whole loop in one process (crest simulate), identification in process, and the paper's
# section VI studies (crest experiment): the components' cores composed without a bus.
crest_add_library(NAME studies
  SOURCES in_process_loop.cpp identification.cpp study.cpp
  HEADERS in_process_loop.hpp identification.hpp study.hpp
  DEPS crest::core_plant_emulator crest::core_encoder_acquisition crest::core_reset_controller
       crest::core_actuator_output crest::core_frequency_identifier crest::runtime)
