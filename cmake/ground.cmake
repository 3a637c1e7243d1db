# The ground-only part of the build: code that runs on the ground station or the
# developer's machine and never in a vehicle. Firmware links msvctl (MSVCTL_SOURCES)
# only; nothing here is in that list, in the installed package or in the cross builds
# (firmware/pil, cmake/arm-none-eabi.cmake, tools/footprint.py).
#
#   c_src/ground/sil.c   the whole software-in-the-loop run in C (msvctl/ground/sil.h),
#                        used by msvctl.simulate (engine "c")
#
# The same rules as the firmware library hold here (C99, no heap, no globals, the
# project's warnings, -ffp-contract=off and MSV_USE_FLOAT inherited from the library).
set(MSVCTL_GROUND_SOURCES
    c_src/ground/sil.c
)
set(MSVCTL_GROUND_HEADERS
    include/msvctl/ground/sil.h
)

# msvctl_add_ground_library(<name> <library> [PIC])
#   A static library from MSVCTL_GROUND_SOURCES on top of <library> (a target made by
#   msvctl_add_library, whose precision and floating-point flags it inherits).
function(msvctl_add_ground_library name base)
    cmake_parse_arguments(ARG "PIC" "" "" ${ARGN})
    set(_srcs "")
    foreach(_s IN LISTS MSVCTL_GROUND_SOURCES)
        list(APPEND _srcs "${PROJECT_SOURCE_DIR}/${_s}")
    endforeach()
    add_library(${name} STATIC ${_srcs})
    target_link_libraries(${name} PUBLIC ${base})
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/c_src)
    msvctl_strict_warnings(${name})
    if(ARG_PIC)
        set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
    endif()
endfunction()
