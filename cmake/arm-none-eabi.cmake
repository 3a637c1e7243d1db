# Cross toolchain for the firmware library on Cortex-M (Debian: gcc-arm-none-eabi).
#   cmake -S . -B build-arm -DCMAKE_TOOLCHAIN_FILE=cmake/arm-none-eabi.cmake \
#         -DMSVCTL_USE_FLOAT=ON -DMSVCTL_BUILD_TESTS=OFF
# (Release, -O3, unless -DCMAKE_BUILD_TYPE says otherwise: the top-level CMakeLists.txt.)
# MSVCTL_ARM_FLAGS selects the core; the default is a Cortex-M4F with a single-precision
# FPU (use MSVCTL_USE_FLOAT=ON there; a Cortex-M7 with -mfpu=fpv5-d16 runs double too).
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(MSVCTL_ARM_PREFIX "arm-none-eabi-" CACHE STRING "cross tool prefix")
set(MSVCTL_ARM_FLAGS "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard"
    CACHE STRING "target CPU flags")

set(CMAKE_C_COMPILER "${MSVCTL_ARM_PREFIX}gcc")
set(CMAKE_AR "${MSVCTL_ARM_PREFIX}ar" CACHE FILEPATH "archiver")
set(CMAKE_RANLIB "${MSVCTL_ARM_PREFIX}ranlib" CACHE FILEPATH "ranlib")
set(CMAKE_C_FLAGS_INIT "${MSVCTL_ARM_FLAGS} -ffunction-sections -fdata-sections")
# No OS, no crt0 for try_compile: test the compiler with a static library.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
