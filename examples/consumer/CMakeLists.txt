# A firmware-style consumer of the installed msvctl package:
#   cmake -S examples/consumer -B build-consumer -DCMAKE_PREFIX_PATH=<msvctl prefix>
# It takes msv_real's precision (MSV_USE_FLOAT) from the imported target.
cmake_minimum_required(VERSION 3.20)
project(msvctl_consumer LANGUAGES C)

find_package(msvctl 0.1 CONFIG REQUIRED)
message(STATUS "msvctl ${msvctl_VERSION} (float: ${msvctl_USE_FLOAT}) from ${msvctl_DIR}")

add_executable(msvctl_consumer main.c)
target_link_libraries(msvctl_consumer PRIVATE msvctl::msvctl)
set_target_properties(msvctl_consumer PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
