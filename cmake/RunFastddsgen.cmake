# cmake -DFASTDDSGEN=... -DIDL=... -DOUT=... -P RunFastddsgen.cmake
# fastddsgen exits 0 even when it fails (a syntax error, a reserved word), and keeps stale files
# without -replace: run it into a fresh folder and check that every output exists.
file(REMOVE_RECURSE "${OUT}")
file(MAKE_DIRECTORY "${OUT}")
execute_process(COMMAND "${FASTDDSGEN}" -replace -d "${OUT}" "${IDL}"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
get_filename_component(stem "${IDL}" NAME_WE)
foreach(f ${stem}.h ${stem}.cxx ${stem}PubSubTypes.h ${stem}PubSubTypes.cxx)
  if(NOT EXISTS "${OUT}/${f}" OR NOT rc EQUAL 0)
    message(FATAL_ERROR "fastddsgen failed on ${IDL} (missing ${f}):\n${out}\n${err}")
  endif()
endforeach()
