# Cost of msv_nav_step on the flight target (Cortex-M4F, float, -O2) under QEMU mps2-an386
# with -icount shift=0 (SysTick: one tick = 40 instructions). By hand:
#   cmake -S bench/nav_cost -B build-navcost -DCMAKE_TOOLCHAIN_FILE=cmake/arm-none-eabi.cmake \
#         -DMSVCTL_USE_FLOAT=ON && cmake --build build-navcost
#   qemu-system-arm -M mps2-an386 -nodefaults -display none -icount shift=0 \
#         -semihosting-config enable=on,target=native -kernel build-navcost/nav_cost.elf
cmake_minimum_required(VERSION 3.20)
project(msvctl_nav_cost LANGUAGES C)
set(MSVCTL_BUILD_TESTS OFF CACHE BOOL "" FORCE)
set(MSVCTL_INSTALL OFF CACHE BOOL "" FORCE)
set(MSVCTL_PYTHON OFF CACHE BOOL "" FORCE)
add_compile_options(-O2)
add_subdirectory(../.. msvctl)
set(_pil "${CMAKE_CURRENT_SOURCE_DIR}/../../firmware/pil")
add_executable(nav_cost nav_cost.c "${_pil}/startup.c" "${_pil}/semihost.c")
target_include_directories(nav_cost PRIVATE "${_pil}")
set_target_properties(nav_cost PROPERTIES SUFFIX ".elf")
target_link_libraries(nav_cost PRIVATE msvctl::msvctl m)
target_link_options(nav_cost PRIVATE "-T${_pil}/mps2_an386.ld" -nostartfiles -Wl,--gc-sections)
