# From a design config to a certified controller file (crone's maths, io's formats).
crest_add_library(NAME design
  SOURCES controller_design.cpp
  HEADERS controller_design.hpp
  DEPS crest::io)
