crest_add_library(NAME common HEADERS errors.hpp format.hpp rounding.hpp)
