add_executable(crest crest/main.cpp crest/cli.cpp crest/design_command.cpp
                     crest/df_command.cpp crest/bode_command.cpp crest/stability_command.cpp
                     crest/bench_command.cpp crest/process_command.cpp crest/launch_command.cpp
                     crest/simulate_command.cpp crest/report_command.cpp
                     crest/bench_lockstep_command.cpp crest/bench_realtime_command.cpp
                     crest/identify_command.cpp
                     crest/experiment_command.cpp crest/monitor_command.cpp
                     crest/security_command.cpp crest/scope_command.cpp crest/observer.cpp
                     crest/udp_floor.cpp)
target_include_directories(crest PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(crest PRIVATE crest::io crest::transport crest::components crest::studies
                                    crest::experiments crest::scope CLI11::CLI11)
crest_set_warnings(crest)
crest_loop_executable(crest)
install(TARGETS crest RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The raw-UDP floor of the five-process realtime loop, beside crest (crest bench realtime runs it).
add_executable(crest-udp-floor bench/udp_floor_loop.cpp)
target_include_directories(crest-udp-floor PRIVATE ${PROJECT_SOURCE_DIR}/components)
crest_set_warnings(crest-udp-floor)
add_dependencies(crest crest-udp-floor)
install(TARGETS crest-udp-floor RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(CREST_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
