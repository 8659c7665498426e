# Benchmarks: executables that print figures; not registered with ctest. Each area adds its block.
