# Installs the vpod build into a scratch prefix, builds the consumer project against it with
# find_package(vpod), and checks that the consumer reads a cloud correctly.
file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)

function(run_step)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT status EQUAL 0)
    message(FATAL_ERROR "step failed (${status}): ${ARGN}\n${out}\n${err}")
  endif()
  set(step_output "${out}" PARENT_SCOPE)
endfunction()

run_step(${CMAKE_COMMAND} --install ${VPOD_BUILD_DIR} --prefix ${prefix})
run_step(${CMAKE_COMMAND} -S ${CONSUMER_SOURCE_DIR} -B ${WORK_DIR}/build -DCMAKE_PREFIX_PATH=${prefix}
         -DCMAKE_BUILD_TYPE=Release)
run_step(${CMAKE_COMMAND} --build ${WORK_DIR}/build)
run_step(${WORK_DIR}/build/consumer ${VPOD_DATA_DIR}/pcl/car6.pcd)
string(STRIP "${step_output}" points)
if(NOT points STREQUAL "10031")
  message(FATAL_ERROR "consumer read ${points} points from car6.pcd, expected 10031")
endif()
message(STATUS "consumer built against the installed vpod and read ${points} points")
