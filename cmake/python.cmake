# The cffi (API mode) extension modules, built by scikit-build-core:
#   msvctl._msvctl_d  (msv_real = double)
#   msvctl._msvctl_f  (msv_real = float, MSV_USE_FLOAT)
# Each links its own PIC copy of the library built from MSVCTL_SOURCES. The cdef is
# generated at build time from the public headers by cmake/gen_cffi.py (never copied
# by hand), and in API mode the compiler checks it against those headers.
find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)

set(_msv_headers "")
foreach(_h IN LISTS MSVCTL_PUBLIC_HEADERS MSVCTL_GROUND_HEADERS)
    list(APPEND _msv_headers "${PROJECT_SOURCE_DIR}/${_h}")
endforeach()
# the ground headers are included by the module source (the library header includes
# only the firmware API)
set(_msv_ground_includes "")
foreach(_h IN LISTS MSVCTL_GROUND_HEADERS)
    string(REGEX REPLACE "^include/" "" _h "${_h}")
    list(APPEND _msv_ground_includes --include "${_h}")
endforeach()

if(DEFINED SKBUILD_PROJECT_NAME)
    set(_msv_pkg_dir "${SKBUILD_PROJECT_NAME}")
else()
    set(_msv_pkg_dir msvctl)
endif()

foreach(_prec double float)
    if(_prec STREQUAL "float")
        set(_sfx f)
        set(_is_float ON)
    else()
        set(_sfx d)
        set(_is_float OFF)
    endif()
    set(_mod "_msvctl_${_sfx}")
    set(_gen "${PROJECT_BINARY_DIR}/cffi/${_mod}.c")
    add_custom_command(
        OUTPUT "${_gen}"
        COMMAND "${Python_EXECUTABLE}" "${PROJECT_SOURCE_DIR}/cmake/gen_cffi.py"
                --module "msvctl.${_mod}" --precision ${_prec}
                --output "${_gen}" --cdef-output "${PROJECT_BINARY_DIR}/cffi/${_mod}.cdef"
                ${_msv_ground_includes} ${_msv_headers}
        DEPENDS "${PROJECT_SOURCE_DIR}/cmake/gen_cffi.py" ${_msv_headers}
        COMMENT "cffi: generating ${_mod}.c from the public headers"
        VERBATIM)

    msvctl_add_library(msvctl_py_${_sfx} FLOAT ${_is_float} PIC)
    msvctl_add_ground_library(msvctl_ground_py_${_sfx} msvctl_py_${_sfx} PIC)
    # The generated glue is cffi's code, not ours: no -Werror on it.
    Python_add_library(${_mod} MODULE WITH_SOABI "${_gen}")
    target_link_libraries(${_mod} PRIVATE msvctl_ground_py_${_sfx} msvctl_py_${_sfx})
    install(TARGETS ${_mod} LIBRARY DESTINATION ${_msv_pkg_dir})
endforeach()

# The sources the PIL firmware is built from, shipped with the package: msvctl.target.pil
# (msvctl run --pil) cross-builds firmware/pil on demand from msvctl/_src.
install(FILES "${PROJECT_SOURCE_DIR}/CMakeLists.txt" DESTINATION ${_msv_pkg_dir}/_src)
install(DIRECTORY "${PROJECT_SOURCE_DIR}/include" "${PROJECT_SOURCE_DIR}/c_src"
                  "${PROJECT_SOURCE_DIR}/firmware" "${PROJECT_SOURCE_DIR}/cmake"
        DESTINATION ${_msv_pkg_dir}/_src)
