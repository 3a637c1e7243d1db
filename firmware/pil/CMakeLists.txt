# msvctl processor-in-the-loop firmware for QEMU's mps2-an386 (Cortex-M4 with FPU).
# Built by python/msvctl/target/pil.py (cached per configuration), or by hand:
#   cmake -S firmware/pil -B build-pil -DCMAKE_TOOLCHAIN_FILE=cmake/arm-none-eabi.cmake \
#         -DMSVCTL_USE_FLOAT=ON -DMSVCTL_PIL_MAX_THRUSTERS=8 && cmake --build build-pil
#   qemu-system-arm -M mps2-an386 -nodefaults -display none -icount shift=0 \
#         -semihosting-config enable=on,target=native -kernel build-pil/msvctl_pil.elf
# (run from the directory that holds the two FIFOs of pil_proto.h; pil.py does all this).
cmake_minimum_required(VERSION 3.20)
project(msvctl_pil LANGUAGES C)

set(MSVCTL_PIL_MAX_THRUSTERS "" CACHE STRING
    "MSV_MAX_THRUSTERS of the firmware and its library (empty: the library's default)")
set(MSVCTL_PIL_OPT "-O2" CACHE STRING "optimisation flags of the firmware and its library")

set(MSVCTL_BUILD_TESTS OFF CACHE BOOL "" FORCE)
set(MSVCTL_INSTALL OFF CACHE BOOL "" FORCE)
set(MSVCTL_PYTHON OFF CACHE BOOL "" FORCE)
separate_arguments(_msv_pil_opt UNIX_COMMAND "${MSVCTL_PIL_OPT}")
add_compile_options(${_msv_pil_opt})
if(NOT MSVCTL_PIL_MAX_THRUSTERS STREQUAL "")
    # the library exports it with its target (MSV_MAX_THRUSTERS=<n>, PUBLIC)
    set(MSVCTL_MAX_THRUSTERS ${MSVCTL_PIL_MAX_THRUSTERS} CACHE STRING "" FORCE)
endif()
add_subdirectory(../.. msvctl)

add_executable(msvctl_pil pil_main.c startup.c semihost.c)
set_target_properties(msvctl_pil PROPERTIES SUFFIX ".elf")
target_link_libraries(msvctl_pil PRIVATE msvctl::msvctl)
msvctl_strict_warnings(msvctl_pil)
target_link_options(msvctl_pil PRIVATE
    "-T${CMAKE_CURRENT_SOURCE_DIR}/mps2_an386.ld" -nostartfiles -Wl,--gc-sections
    "-Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/msvctl_pil.map")
set_target_properties(msvctl_pil PROPERTIES LINK_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/mps2_an386.ld")
