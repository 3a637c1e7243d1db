# Every tests/c/test_*.c is one executable and one ctest test, linked to the library
# exactly as firmware links it (msvctl::msvctl, same precision, same warnings); the tests
# of the ground-only code (test_sil*.c) link msvctl::ground too.
file(GLOB _msv_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.c")
if(NOT _msv_tests)
    message(FATAL_ERROR "no C tests found in ${CMAKE_CURRENT_SOURCE_DIR}")
endif()
foreach(_src IN LISTS _msv_tests)
    get_filename_component(_name "${_src}" NAME_WE)
    add_executable(${_name} "${_src}")
    target_link_libraries(${_name} PRIVATE msvctl::msvctl)
    if(_name MATCHES "^test_sil")
        target_link_libraries(${_name} PRIVATE msvctl::ground)
    endif()
    msvctl_strict_warnings(${_name})
    add_test(NAME ${_name} COMMAND ${_name})
    set_tests_properties(${_name} PROPERTIES TIMEOUT 60)
endforeach()
