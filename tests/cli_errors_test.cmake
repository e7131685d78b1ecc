# Bad usage exits non-zero with a message; a missing rig file names the file.
execute_process(COMMAND ${GRIDLIGHT} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(rc EQUAL 0)
  message(FATAL_ERROR "gridlight without a subcommand should fail")
endif()
execute_process(COMMAND ${GRIDLIGHT} demo --rig /nonexistent/rig.yml --out /tmp/gridlight-cli-error-test
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 1 OR NOT err MATCHES "/nonexistent/rig.yml: file not found")
  message(FATAL_ERROR "missing rig: expected exit 1 naming the file, got ${rc}:\n${out}\n${err}")
endif()
file(REMOVE_RECURSE /tmp/gridlight-cli-error-test)
