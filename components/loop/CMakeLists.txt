# The I/O-free cores of the components, shared with crest simulate.
crest_add_library(NAME loop
  SOURCES params.cpp cores.cpp record.cpp closed_loop.cpp identification.cpp trajectory.cpp study.cpp
  HEADERS params.hpp cores.hpp record.hpp closed_loop.hpp identification.hpp trajectory.hpp study.hpp
  DEPS crest::io crest::transport)
