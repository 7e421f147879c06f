# The control maths of the paper: no DDS, no I/O, no threads.
crest_add_library(NAME crone_core
  SOURCES core/zpk.cpp core/frequency_data.cpp core/plant.cpp core/sections.cpp core/state_space.cpp
  HEADERS core/types.hpp core/zpk.hpp core/frequency_data.hpp core/plant.hpp core/sections.hpp
          core/state_space.hpp
  DEPS crest::common Eigen3::Eigen)

crest_add_library(NAME crone_df
  SOURCES df/reset_system.cpp df/describing_function.cpp
  HEADERS df/reset_system.hpp df/describing_function.hpp
  DEPS crest::crone_core)

crest_add_library(NAME crone_design
  SOURCES design/oustaloup.cpp design/crone1.cpp design/analysis.cpp
  HEADERS design/oustaloup.hpp design/crone1.hpp design/analysis.hpp
  DEPS crest::crone_df)

crest_add_library(NAME crone_sim
  SOURCES sim/discrete_controller.cpp sim/harmonics.cpp sim/discrete_plant.cpp sim/loop_as_run.cpp
  HEADERS sim/discrete_controller.hpp sim/harmonics.hpp sim/discrete_plant.hpp sim/loop_sample.hpp
          sim/loop_as_run.hpp
  DEPS crest::crone_design)

# Fourth-order trajectories (Lambrechts et al. 2005) for the tracking experiment.
crest_add_library(NAME crone_motion
  SOURCES motion/trajectory.cpp
  HEADERS motion/trajectory.hpp
  DEPS crest::common)

# Identification of a loop from its record: the excitation a plan describes (messages::ExcitationPlan,
# a plain struct) and the estimators of S, T and L.
crest_add_library(NAME crone_identification
  SOURCES identification/excitation.cpp identification/estimators.cpp
  HEADERS identification/excitation.hpp identification/estimators.hpp
  DEPS crest::crone_sim crest::messages)

# CSDP from Debian's libsdp-dev: no CMake or pkg-config file (cmake/FindCSDP.cmake).
find_package(CSDP REQUIRED)
crest_add_library(NAME crone_stability
  SOURCES stability/sdp.cpp stability/closed_loop.cpp stability/certificate.cpp
          stability/frequency_domain.cpp
  HEADERS stability/sdp.hpp stability/closed_loop.hpp stability/certificate.hpp
          stability/frequency_domain.hpp
  DEPS crest::crone_design
  PRIVATE_DEPS CSDP::CSDP)
