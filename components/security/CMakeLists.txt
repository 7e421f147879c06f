# DDS-Security files: the CA, identities, governance and permissions of a deployment, made and
# checked with the openssl tool (crest security init / check, and every secured participant).
crest_add_library(NAME security
  SOURCES security.cpp
  HEADERS security.hpp
  DEPS crest::common
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
