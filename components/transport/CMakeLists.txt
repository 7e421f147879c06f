# The transport: Bus over memory, Fast DDS and Cyclone DDS. Code for the IDL types is generated at
# build time for each vendor and never committed.
option(CREST_WITH_FASTDDS "Build the Fast DDS backend" ON)
option(CREST_WITH_CYCLONEDDS "Build the Cyclone DDS backend" ON)
find_package(tinyxml2 REQUIRED)

set(CREST_IDL ${PROJECT_SOURCE_DIR}/idl/crest.idl)

# The plain message structs and topic names, header-only: what an I/O-free core or a driver needs
# of the wire, without linking any DDS.
crest_add_library(NAME messages HEADERS messages.hpp topics.hpp)

crest_add_library(NAME transport
  SOURCES bus.cpp qos.cpp qos_xml.cpp validation.cpp memory/memory_backend.cpp
  HEADERS bus.hpp backend.hpp qos.hpp qos_xml.hpp validation.hpp wire_fields.hpp
  DEPS crest::common crest::messages crest::security
  PRIVATE_DEPS tinyxml2::tinyxml2)
target_compile_definitions(crest_transport PRIVATE
  CREST_SOURCE_QOS_DIR="${PROJECT_SOURCE_DIR}/deploy/qos"
  CREST_INSTALLED_QOS_DIR="${CMAKE_INSTALL_FULL_DATADIR}/crest/qos")
install(FILES ${PROJECT_SOURCE_DIR}/deploy/qos/fastdds.xml ${PROJECT_SOURCE_DIR}/deploy/qos/cyclonedds.xml
        DESTINATION ${CMAKE_INSTALL_DATADIR}/crest/qos)

if(CREST_WITH_FASTDDS)
  find_package(fastcdr REQUIRED)
  find_package(fastrtps REQUIRED)
  find_program(FASTDDSGEN fastddsgen REQUIRED)
  set(fast_out ${CMAKE_CURRENT_BINARY_DIR}/generated/fastdds)
  set(fast_sources ${fast_out}/crest.cxx ${fast_out}/crestPubSubTypes.cxx)
  add_custom_command(
    OUTPUT ${fast_sources} ${fast_out}/crest.h ${fast_out}/crestPubSubTypes.h
    COMMAND ${CMAKE_COMMAND} -DFASTDDSGEN=${FASTDDSGEN} -DIDL=${CREST_IDL} -DOUT=${fast_out}
            -P ${PROJECT_SOURCE_DIR}/cmake/RunFastddsgen.cmake
    DEPENDS ${CREST_IDL} ${PROJECT_SOURCE_DIR}/cmake/RunFastddsgen.cmake
    COMMENT "fastddsgen idl/crest.idl")
  # Generated code is compiled without crest's warning flags.
  add_library(crest_transport_fastdds_types OBJECT ${fast_sources})
  target_include_directories(crest_transport_fastdds_types PUBLIC ${fast_out})
  target_link_libraries(crest_transport_fastdds_types PUBLIC fastrtps fastcdr)
  add_library(crest_transport_fastdds OBJECT fastdds/fastdds_backend.cpp ${fast_out}/crestPubSubTypes.h)
  target_include_directories(crest_transport_fastdds PRIVATE ${PROJECT_SOURCE_DIR}/components ${fast_out})
  target_link_libraries(crest_transport_fastdds PRIVATE fastrtps fastcdr crest::common crest::security)
  crest_set_warnings(crest_transport_fastdds)
  target_sources(crest_transport PRIVATE $<TARGET_OBJECTS:crest_transport_fastdds>
                                         $<TARGET_OBJECTS:crest_transport_fastdds_types>)
  target_link_libraries(crest_transport PRIVATE fastrtps fastcdr)
  target_compile_definitions(crest_transport PRIVATE CREST_HAVE_FASTDDS)
endif()

if(CREST_WITH_CYCLONEDDS)
  find_package(CycloneDDS REQUIRED)
  idlc_generate(TARGET crest_transport_cyclonedds_types FILES ${CREST_IDL} DEFAULT_EXTENSIBILITY final)
  add_library(crest_transport_cyclonedds OBJECT cyclonedds/cyclonedds_backend.cpp)
  # The generated C source compiles once, in crest_transport_cyclonedds_c; the backend takes only
  # its header.
  target_include_directories(crest_transport_cyclonedds PRIVATE ${PROJECT_SOURCE_DIR}/components
                             $<TARGET_PROPERTY:crest_transport_cyclonedds_types,INTERFACE_INCLUDE_DIRECTORIES>)
  target_link_libraries(crest_transport_cyclonedds PRIVATE CycloneDDS::ddsc crest::common crest::security)
  # Where the DDS-Security plugins are: beside libddsc, in Debian's libddsc0debian/.
  get_target_property(ddsc_location CycloneDDS::ddsc LOCATION)
  get_filename_component(ddsc_dir "${ddsc_location}" DIRECTORY)
  find_path(CREST_CYCLONEDDS_SECURITY_DIR libdds_security_auth.so
            PATHS ${ddsc_dir}/libddsc0debian ${ddsc_dir} NO_DEFAULT_PATH)
  if(NOT CREST_CYCLONEDDS_SECURITY_DIR)
    set(CREST_CYCLONEDDS_SECURITY_DIR ${ddsc_dir})
  endif()
  target_compile_definitions(crest_transport_cyclonedds PRIVATE
    CREST_CYCLONEDDS_SECURITY_DIR="${CREST_CYCLONEDDS_SECURITY_DIR}")
  add_dependencies(crest_transport_cyclonedds crest_transport_cyclonedds_c)
  crest_set_warnings(crest_transport_cyclonedds)
  add_library(crest_transport_cyclonedds_c OBJECT)
  target_link_libraries(crest_transport_cyclonedds_c PRIVATE CycloneDDS::ddsc crest_transport_cyclonedds_types)
  target_sources(crest_transport PRIVATE $<TARGET_OBJECTS:crest_transport_cyclonedds>
                                         $<TARGET_OBJECTS:crest_transport_cyclonedds_c>)
  target_link_libraries(crest_transport PRIVATE CycloneDDS::ddsc)
  target_compile_definitions(crest_transport PRIVATE CREST_HAVE_CYCLONEDDS)
endif()
