# The installed package, as a lab would use it:
#  1. crest installs into a scratch prefix; its exported targets name no absolute library path;
#  2. a separate project links every exported target and designs the paper's controller;
#  3. an out-of-tree driver library (driver/) builds against it;
#  4. the installed, unmodified crest launch runs a deployment whose encoder and DAC are that
#     driver's, and its record equals the installed crest simulate's of the same loop, to the byte.
file(REMOVE_RECURSE "${WORK_DIR}")
set(prefix "${WORK_DIR}/prefix")
function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
endfunction()

run("install" ${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${prefix}")
file(GLOB target_files "${prefix}/lib/cmake/crest/crestTargets*.cmake")
foreach(f ${target_files})
  file(STRINGS "${f}" links REGEX "INTERFACE_LINK_LIBRARIES")
  foreach(line ${links})
    if(line MATCHES "\"[^\"]*/[^\"]*\"")
      message(FATAL_ERROR "${f} names an absolute library path: ${line}")
    endif()
  endforeach()
endforeach()

# The deploy and parameter templates come with the package, and run from where they were
# installed: the installed crest simulate of the installed deploy/local.yaml.
foreach(f deploy/local.yaml deploy/local-realtime.yaml deploy/params/reset_controller.yaml
          deploy/designs/paper_table1.yaml deploy/qos/cyclonedds.xml deploy/README.md)
  if(NOT EXISTS "${prefix}/share/crest/${f}")
    message(FATAL_ERROR "the package has no share/crest/${f}")
  endif()
endforeach()
run("crest simulate of the installed deploy/local.yaml" "${prefix}/bin/crest" simulate
    "${prefix}/share/crest/deploy/local.yaml" --duration-s 0.05)

run("configuring the consumer" ${CMAKE_COMMAND} -S "${CONSUMER_DIR}" -B "${WORK_DIR}/consumer" -G "${GENERATOR}"
    "-DCMAKE_PREFIX_PATH=${prefix}")
run("building the consumer" ${CMAKE_COMMAND} --build "${WORK_DIR}/consumer")
run("the consumer" "${WORK_DIR}/consumer/consumer")

run("configuring the driver" ${CMAKE_COMMAND} -S "${DRIVER_DIR}" -B "${WORK_DIR}/driver" -G "${GENERATOR}"
    "-DCMAKE_PREFIX_PATH=${prefix}")
run("building the driver" ${CMAKE_COMMAND} --build "${WORK_DIR}/driver")
set(driver "${WORK_DIR}/driver/libstage_io.so")

# The same loop twice: the stage through the driver (no plant emulator), and crest simulate's.
set(p "${SOURCE_DIR}/deploy/params")
set(run_dir "${WORK_DIR}/run")
file(MAKE_DIRECTORY "${run_dir}")
file(WRITE "${run_dir}/encoder.yaml" "driver:\n  library: ${driver}\n  name: stage_encoder\n  options: { stage: ${p}/plant_emulator.yaml }\nresolution_m: 1.0e-8\noffset_m: 0.0\ndirection: 1\n")
file(WRITE "${run_dir}/dac.yaml" "driver: { library: ${driver}, name: stage_dac }\nlimit: 10.0\nslew_per_s: 1.0e6\ndac_bits: 16\ndac_range: 10.0\nsafe_value: 0.0\nwatchdog_periods: 10\n")
set(header "mode: lockstep\nsample_rate_hz: 20000\ncertify: { delay: ignore }\nduration_s: 0.3\ndomain_id: 121\nqos_dir: ${prefix}/share/crest/qos\nnetwork: { interface: 127.0.0.1, peers: [127.0.0.1], multicast: false, shared_memory: false }\n")
file(WRITE "${run_dir}/stage.yaml" "name: stage\n${header}hosts:\n  lab:\n    processes:\n      stage: { bus: cyclonedds, components: [encoder_acquisition, reset_controller, actuator_output] }\ncomponents:\n  encoder_acquisition: encoder.yaml\n  reset_controller: ${p}/reset_controller.yaml\n  actuator_output: dac.yaml\n")
file(WRITE "${run_dir}/simulated.yaml" "name: simulated\n${header}hosts:\n  lab:\n    processes:\n      emulator: { bus: cyclonedds, components: [plant_emulator] }\n      loop: { bus: cyclonedds, components: [encoder_acquisition, reset_controller, actuator_output] }\ncomponents:\n  plant_emulator: ${p}/plant_emulator.yaml\n  encoder_acquisition: ${p}/encoder_acquisition.yaml\n  reset_controller: ${p}/reset_controller.yaml\n  actuator_output: ${p}/actuator_output.yaml\n")
run("the installed crest launch with the driver" "${prefix}/bin/crest" launch "${run_dir}/stage.yaml" --record "${run_dir}/launched.csv"
    --run-dir "${run_dir}" --json)
run("the installed crest simulate" "${prefix}/bin/crest" simulate "${run_dir}/simulated.yaml" --record "${run_dir}/simulated.csv")
file(READ "${run_dir}/launched.csv" launched)
file(READ "${run_dir}/simulated.csv" simulated)
string(LENGTH "${simulated}" bytes)
if(bytes LESS 100000)
  message(FATAL_ERROR "crest simulate's record is only ${bytes} bytes")
endif()
if(NOT launched STREQUAL simulated)
  message(FATAL_ERROR "the record through the driver differs from crest simulate's (${run_dir})")
endif()
message(STATUS "the driver's run and crest simulate agree on all ${bytes} bytes of the record")

# A driver library for another ABI version is refused before anything starts, naming both versions.
file(READ "${DRIVER_DIR}/stage_io.cpp" source)
string(REPLACE "CREST_DRIVER_PLUGIN(Register)" "extern \"C\" __attribute__((visibility(\"default\"))) uint32_t crest_driver_abi_version() { return 1000; }\nextern \"C\" __attribute__((visibility(\"default\"))) void crest_register_drivers(DriverRegistrar& r) { Register(r); }" source "${source}")
file(MAKE_DIRECTORY "${WORK_DIR}/old_driver")
file(WRITE "${WORK_DIR}/old_driver/stage_io.cpp" "${source}")
file(READ "${DRIVER_DIR}/CMakeLists.txt" cmakelists)
file(WRITE "${WORK_DIR}/old_driver/CMakeLists.txt" "${cmakelists}")
run("configuring the old driver" ${CMAKE_COMMAND} -S "${WORK_DIR}/old_driver" -B "${WORK_DIR}/old_driver/build" -G "${GENERATOR}"
    "-DCMAKE_PREFIX_PATH=${prefix}")
run("building the old driver" ${CMAKE_COMMAND} --build "${WORK_DIR}/old_driver/build")
file(READ "${run_dir}/encoder.yaml" encoder)
string(REPLACE "${driver}" "${WORK_DIR}/old_driver/build/libstage_io.so" encoder "${encoder}")
file(WRITE "${run_dir}/encoder.yaml" "${encoder}")
execute_process(COMMAND "${prefix}/bin/crest" launch "${run_dir}/stage.yaml" --run-dir "${run_dir}" RESULT_VARIABLE rc
                OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "built for crest driver ABI version 1000; this crest \\([0-9.]+\\) has driver ABI version [0-9]+")
  message(FATAL_ERROR "the old driver was not refused as it should be (exit ${rc}):\n${out}\n${err}")
endif()
file(REMOVE_RECURSE "${WORK_DIR}")
