# File formats: strict YAML parameters, design configs, controller files, design reports, loop records.
crest_add_library(NAME io
  SOURCES strict_yaml.cpp design_config.cpp json_util.cpp controller_file.cpp design_report.cpp
          element_file.cpp certificate_json.cpp record.cpp driver_spec.cpp
  HEADERS strict_yaml.hpp strict_yaml_inl.hpp design_config.hpp json_util.hpp controller_file.hpp
          design_report.hpp element_file.hpp certificate_json.hpp record.hpp driver_spec.hpp
  DEPS crest::crone_sim crest::crone_stability yaml-cpp nlohmann_json::nlohmann_json)
