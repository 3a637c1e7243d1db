# msvctl -- one C code base, two products:
#  * the static library `msvctl` for flight firmware (installed with a CMake package,
#    find_package(msvctl CONFIG) -> msvctl::msvctl), optionally cross-built for Cortex-M
#    with -DCMAKE_TOOLCHAIN_FILE=cmake/arm-none-eabi.cmake;
#  * under scikit-build-core (pip install .), the cffi extension modules
#    msvctl._msvctl_d (double) and msvctl._msvctl_f (float) built from the same sources,
#    plus the ground-only SIL loop (cmake/ground.cmake), which firmware never links.
cmake_minimum_required(VERSION 3.20)

# A release build by default: a single-config generator (Ninja, Makefiles) given no build
# type (no -DCMAKE_BUILD_TYPE, no CMAKE_BUILD_TYPE in the environment) would compile with no
# -O at all, that is -O0 (a step then costs four times its budget on the Cortex-M4F).
# Only the top-level project decides: before project() the variable is defined only if the
# user gave one, and a parent project (firmware/pil, bench/nav_cost) has already made its
# own choice. An explicit type, the empty one included (-DCMAKE_BUILD_TYPE=, flags given
# in CMAKE_C_FLAGS alone, as tools/footprint.py does), is kept as given.
get_property(_msv_multi_config GLOBAL PROPERTY GENERATOR_IS_MULTI_CONFIG)
if(NOT _msv_multi_config AND NOT DEFINED CMAKE_BUILD_TYPE AND NOT DEFINED ENV{CMAKE_BUILD_TYPE})
    set(CMAKE_BUILD_TYPE Release CACHE STRING
        "Choose the type of build: Release (the default here), Debug, RelWithDebInfo, MinSizeRel, or empty")
endif()

# The version has one source of truth: MSV_VERSION_* in include/msvctl/types.h
# (pyproject.toml reads it from there too).
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/include/msvctl/types.h" _msv_version_lines
     REGEX "^#define MSV_VERSION_(MAJOR|MINOR|PATCH) +[0-9]+")
foreach(_part MAJOR MINOR PATCH)
    string(REGEX MATCH "MSV_VERSION_${_part} +([0-9]+)" _m "${_msv_version_lines}")
    if(NOT _m)
        message(FATAL_ERROR "MSV_VERSION_${_part} not found in include/msvctl/types.h")
    endif()
    set(_msv_version_${_part} "${CMAKE_MATCH_1}")
endforeach()

project(msvctl
    VERSION "${_msv_version_MAJOR}.${_msv_version_MINOR}.${_msv_version_PATCH}"
    DESCRIPTION "Robust 6-DOF control (NDOB + explicit nonlinear MPC) for underwater vehicles"
    LANGUAGES C)

if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
    set(_msv_top_level ON)
else()
    set(_msv_top_level OFF)
endif()
if(DEFINED SKBUILD)
    set(_msv_skbuild ON)
else()
    set(_msv_skbuild OFF)
endif()
if(_msv_top_level AND NOT _msv_skbuild)
    set(_msv_tests_default ON)
else()
    set(_msv_tests_default OFF)
endif()

option(MSVCTL_USE_FLOAT "msv_real = float (exported with the target as MSV_USE_FLOAT)" OFF)
# The largest thruster count of the static arrays (types.h), exported with the target as
# MSV_MAX_THRUSTERS=<n>: a consumer sees the library's layout, and one that asks for another
# (MSVCTL_MAX_THRUSTERS before find_package) fails to configure (cmake/msvctlConfig.cmake.in).
# 1..31: masks of n bits are formed as (1u << n) - 1 in an unsigned of 32 bits.
set(MSVCTL_MAX_THRUSTERS 8 CACHE STRING "Largest thruster count (1..31; the tests use 8)")
if(NOT MSVCTL_MAX_THRUSTERS MATCHES "^[0-9]+$" OR MSVCTL_MAX_THRUSTERS LESS 1 OR
   MSVCTL_MAX_THRUSTERS GREATER 31)
    message(FATAL_ERROR "MSVCTL_MAX_THRUSTERS must be an integer 1..31, not '${MSVCTL_MAX_THRUSTERS}'")
endif()
option(MSVCTL_WERROR "Treat compiler warnings as errors" ON)
option(MSVCTL_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(MSVCTL_COVERAGE "Build with --coverage (gcov)" OFF)
option(MSVCTL_BUILD_TESTS "Build the C unit tests (ctest)" ${_msv_tests_default})
option(MSVCTL_PYTHON "Build the cffi extension modules (set by scikit-build-core)" ${_msv_skbuild})
if(MSVCTL_PYTHON)
    set(_msv_install_default OFF)
else()
    set(_msv_install_default ${_msv_top_level})
endif()
option(MSVCTL_INSTALL "Install the firmware library and its CMake package" ${_msv_install_default})
# The ground-only library msvctl_ground (cmake/ground.cmake): the C tests need it; firmware
# and cross builds (tests off, Python off) never build it.
if(MSVCTL_BUILD_TESTS AND NOT CMAKE_CROSSCOMPILING)
    set(_msv_ground_default ON)
else()
    set(_msv_ground_default OFF)
endif()
option(MSVCTL_GROUND "Build msvctl_ground, the SIL loop in C (never linked by firmware)"
       ${_msv_ground_default})

include(GNUInstallDirs)
include(cmake/sources.cmake)
include(cmake/msvctl_target.cmake)
include(cmake/ground.cmake)

# Instrumentation applies to everything built here (library and tests alike).
if(MSVCTL_SANITIZE)
    add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all
                        -fno-omit-frame-pointer -g)
    add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=all)
endif()
if(MSVCTL_COVERAGE)
    add_compile_options(--coverage -O0 -g)
    add_link_options(--coverage)
endif()

# The firmware library.
msvctl_add_library(msvctl FLOAT ${MSVCTL_USE_FLOAT})
add_library(msvctl::msvctl ALIAS msvctl)
if(MSVCTL_GROUND)
    msvctl_add_ground_library(msvctl_ground msvctl)
    add_library(msvctl::ground ALIAS msvctl_ground)
endif()

if(MSVCTL_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests/c)
endif()

if(MSVCTL_PYTHON)
    include(cmake/python.cmake)
endif()

if(MSVCTL_INSTALL)
    include(cmake/install.cmake)
endif()
