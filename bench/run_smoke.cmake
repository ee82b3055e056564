# Runs one benchmark at its smoke size and checks the JSON it wrote: valid, with at least one
# benchmark entry, no error, and a positive time.
execute_process(COMMAND ${BENCH} --benchmark_filter=${FILTER} --benchmark_min_time=0.01
                        --benchmark_out=${OUT} --benchmark_out_format=json
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "benchmark exited with ${rc}: ${out} ${err}")
endif()
file(READ ${OUT} json)
string(JSON n LENGTH "${json}" benchmarks)
if(n LESS 1)
  message(FATAL_ERROR "benchmark JSON ${OUT} has no entries")
endif()
string(JSON name GET "${json}" benchmarks 0 name)
string(JSON time GET "${json}" benchmarks 0 real_time)
string(JSON error ERROR_VARIABLE no_error GET "${json}" benchmarks 0 error_occurred)
if(error STREQUAL "ON" OR error STREQUAL "true")
  message(FATAL_ERROR "benchmark ${name} reported an error")
endif()
if(NOT time GREATER 0)
  message(FATAL_ERROR "benchmark ${name} reported time ${time}")
endif()
message(STATUS "${name}: ${time} per iteration; JSON in ${OUT}")
