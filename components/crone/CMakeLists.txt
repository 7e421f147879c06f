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
  SOURCES sim/discrete_controller.cpp sim/harmonics.cpp
  HEADERS sim/discrete_controller.hpp sim/harmonics.hpp
  DEPS crest::crone_design)
