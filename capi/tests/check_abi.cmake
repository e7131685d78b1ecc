# abidiff exit status is a bit field: 4 = ABI changed (e.g. functions added), 8 = incompatible.
execute_process(COMMAND ${ABIDIFF} --headers-dir2 ${HEADERS} --no-show-locs ${BASELINE} ${LIB}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(rc GREATER_EQUAL 8 OR rc EQUAL 1 OR rc EQUAL 2 OR rc EQUAL 3)
  message(FATAL_ERROR "abidiff: incompatible ABI change or error (${rc}) against ${BASELINE}:\n${out}\n${err}")
endif()
message(STATUS "abidiff status ${rc}\n${out}")
