# Benchmarks of the C core (built and run by bench/bench.py). Uses the library's own
# target, so the source list stays in cmake/sources.cmake.
cmake_minimum_required(VERSION 3.20)
project(msvctl_bench LANGUAGES C)
set(MSVCTL_BUILD_TESTS OFF CACHE BOOL "" FORCE)
set(MSVCTL_INSTALL OFF CACHE BOOL "" FORCE)
add_subdirectory(.. msvctl)
add_executable(bench_ctrl bench_ctrl.c)
target_link_libraries(bench_ctrl PRIVATE msvctl::msvctl)
