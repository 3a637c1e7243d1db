# Every tests/c/test_*.c is one executable and one ctest test, linked to the library
# exactly as firmware links it (msvctl::msvctl, same precision, same warnings); the tests
# of the ground-only code (test_sil*.c) link msvctl::ground too.
file(GLOB _msv_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.c")
if(NOT _msv_tests)
    message(FATAL_ERROR "no C tests found in ${CMAKE_CURRENT_SOURCE_DIR}")
endif()

# The test vehicle (test_vehicle.h) is the Python package's vehicle file, generated into
# the build tree whenever the file or the generator changes (tomllib: Python >= 3.11).
find_package(Python3 3.11 REQUIRED COMPONENTS Interpreter)
set(_msv_vehicle_toml "${PROJECT_SOURCE_DIR}/python/msvctl/vehicles/jiaolong.toml")
set(_msv_vehicle_gen "${PROJECT_SOURCE_DIR}/tools/gen_test_vehicle.py")
set(_msv_vehicle_dir "${CMAKE_CURRENT_BINARY_DIR}/generated")
add_custom_command(
    OUTPUT "${_msv_vehicle_dir}/test_vehicle_data.h"
    COMMAND Python3::Interpreter "${_msv_vehicle_gen}" "${_msv_vehicle_toml}"
            "${_msv_vehicle_dir}/test_vehicle_data.h"
    DEPENDS "${_msv_vehicle_toml}" "${_msv_vehicle_gen}"
    COMMENT "Generating test_vehicle_data.h from jiaolong.toml"
    VERBATIM)
add_custom_target(msvctl_test_vehicle DEPENDS "${_msv_vehicle_dir}/test_vehicle_data.h")

foreach(_src IN LISTS _msv_tests)
    get_filename_component(_name "${_src}" NAME_WE)
    add_executable(${_name} "${_src}")
    target_link_libraries(${_name} PRIVATE msvctl::msvctl)
    target_include_directories(${_name} PRIVATE "${_msv_vehicle_dir}")
    add_dependencies(${_name} msvctl_test_vehicle)
    if(_name MATCHES "^test_sil")
        target_link_libraries(${_name} PRIVATE msvctl::ground)
    endif()
    msvctl_strict_warnings(${_name})
    add_test(NAME ${_name} COMMAND ${_name})
    set_tests_properties(${_name} PROPERTIES TIMEOUT 60)
endforeach()
