# Benchmarks (JSON output). The smoke sizes are run by ctest; full runs are documented in
# bench/RESULTS.md.
