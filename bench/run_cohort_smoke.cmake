# Runs bench_cohort.sh at its smoke size (2 small phantoms, 2 x 2 poses) and checks its JSON:
# valid, both patients done, none failed, positive patients per hour and a prepare/sweep split.
execute_process(COMMAND ${SCRIPT} ${COXA} ${WORK} 2 small 0,10,10 --jobs 2 --backend cpu
                RESULT_VARIABLE rc OUTPUT_VARIABLE json ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "bench_cohort.sh exited with ${rc}: ${json} ${err}")
endif()
string(JSON patients GET "${json}" patients)
string(JSON failed GET "${json}" failed)
string(JSON rate GET "${json}" patients_per_hour)
string(JSON prepare GET "${json}" prepare_seconds)
string(JSON sweep GET "${json}" sweep_seconds)
if(NOT patients EQUAL 2 OR NOT failed EQUAL 0 OR NOT rate GREATER 0 OR NOT prepare GREATER 0
   OR NOT sweep GREATER 0)
  message(FATAL_ERROR "bench_cohort.sh JSON is not plausible: ${json}")
endif()
message(STATUS "cohort smoke: ${rate} patients/h, prepare ${prepare} s, sweep ${sweep} s")
