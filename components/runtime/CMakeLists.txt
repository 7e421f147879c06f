# The component runtime: deploy files, the component interface, the process host.
find_package(spdlog REQUIRED)
find_package(OpenSSL REQUIRED)  # libcrypto: the seal of every status (status_seal.hpp)
crest_add_library(NAME runtime
  SOURCES ports.cpp deploy.cpp component.cpp host.cpp host_check.cpp priority.cpp rate_loop.cpp component_main.cpp supervisor.cpp launcher.cpp
          status_seal.cpp deployment_digest.cpp
  HEADERS ports.hpp deploy.hpp component.hpp host.hpp priority.hpp rate_loop.hpp component_main.hpp supervisor.hpp launcher.hpp latency_histogram.hpp device_registry.hpp
          spsc_queue.hpp status_seal.hpp deployment_digest.hpp
  DEPS crest::transport crest::io crest::security spdlog::spdlog
  PRIVATE_DEPS CLI11::CLI11 OpenSSL::Crypto)
