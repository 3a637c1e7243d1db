# msvctl_add_library(<name> FLOAT <ON|OFF> [PIC])
#   A static library from MSVCTL_SOURCES (cmake/sources.cmake) with the public include
#   dir, libm, C99 and the project's warnings. FLOAT ON adds the PUBLIC definition
#   MSV_USE_FLOAT, so that every consumer sees the same msv_real as the library, and
#   MSV_MAX_THRUSTERS=${MSVCTL_MAX_THRUSTERS} is PUBLIC too (the same layout).
#   Floating-point policy (docs/firmware.md, "Same numbers on host and target"): no contraction
#   (-ffp-contract=off, PUBLIC: exported with the target), so that a * b + c is rounded
#   twice on every compiler and core, with or without an FMA unit (the Cortex-M4F has
#   one, x86-64 without -march has none). -ffast-math is refused by c_src/msv_internal.h.
#
# msvctl_strict_warnings(<target>)
#   -Wall -Wextra -Wpedantic -Wconversion -Wshadow (+ -Werror with MSVCTL_WERROR) on
#   gcc/clang, /W4 (+ /WX) on MSVC. Also used for the C tests.

function(msvctl_strict_warnings target)
    if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
        target_compile_options(${target} PRIVATE
            -Wall -Wextra -Wpedantic -Wconversion -Wshadow
            $<$<BOOL:${MSVCTL_WERROR}>:-Werror>)
    elseif(MSVC)
        target_compile_options(${target} PRIVATE /W4 $<$<BOOL:${MSVCTL_WERROR}>:/WX>)
    endif()
    set_target_properties(${target} PROPERTIES
        C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
endfunction()

function(msvctl_add_library name)
    cmake_parse_arguments(ARG "PIC" "FLOAT" "" ${ARGN})
    set(_srcs "")
    foreach(_s IN LISTS MSVCTL_SOURCES)
        list(APPEND _srcs "${PROJECT_SOURCE_DIR}/${_s}")
    endforeach()
    add_library(${name} STATIC ${_srcs})
    target_include_directories(${name}
        PUBLIC
            $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
            $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
        PRIVATE
            ${PROJECT_SOURCE_DIR}/c_src)
    target_compile_features(${name} PUBLIC c_std_99)
    target_compile_options(${name} PUBLIC
        $<$<OR:$<C_COMPILER_ID:GNU>,$<C_COMPILER_ID:Clang>,$<C_COMPILER_ID:AppleClang>>:-ffp-contract=off>)
    # sqrt without errno: the library never reads errno, and the square roots it takes are of
    # non-negative values it has checked (pivots, norms); without the flag every sqrtf is an
    # inline vsqrt plus a libm call for the errno of a negative argument, whose frame the
    # static stack analysis counts on the step's deepest path (docs/firmware.md). IEEE sqrt
    # is correctly rounded either way: the same numbers.
    target_compile_options(${name} PRIVATE
        $<$<OR:$<C_COMPILER_ID:GNU>,$<C_COMPILER_ID:Clang>,$<C_COMPILER_ID:AppleClang>>:-fno-math-errno>)
    if(ARG_FLOAT)
        target_compile_definitions(${name} PUBLIC MSV_USE_FLOAT)
    endif()
    # the static arrays' size, as the library was built (types.h; MSV_CTRL_ABI checks it at
    # run time too)
    target_compile_definitions(${name} PUBLIC MSV_MAX_THRUSTERS=${MSVCTL_MAX_THRUSTERS})
    # libm: part of libc on MSVC; newlib and glibc ship it as libm.
    if(NOT MSVC)
        target_link_libraries(${name} PUBLIC m)
    endif()
    msvctl_strict_warnings(${name})
    if(ARG_PIC)
        set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
    endif()
endfunction()
