# The component runtime: deploy files, the component interface, the process host.
find_package(spdlog REQUIRED)
crest_add_library(NAME runtime
  SOURCES deploy.cpp component.cpp host.cpp
  HEADERS deploy.hpp component.hpp host.hpp latency_histogram.hpp device_registry.hpp
  DEPS crest::transport crest::io spdlog::spdlog)
