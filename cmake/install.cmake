# Installs the firmware library, its headers and a relocatable CMake package:
#   find_package(msvctl CONFIG REQUIRED)  ->  target msvctl::msvctl
# (with MSV_USE_FLOAT in its interface when built with MSVCTL_USE_FLOAT=ON).
include(CMakePackageConfigHelpers)

set(MSVCTL_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/msvctl")

install(TARGETS msvctl EXPORT msvctlTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
# Public headers only: c_src/ (private helpers) is not installed.
foreach(_h IN LISTS MSVCTL_PUBLIC_HEADERS)
    install(FILES "${PROJECT_SOURCE_DIR}/${_h}"
            DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/msvctl)
endforeach()
install(EXPORT msvctlTargets
    NAMESPACE msvctl::
    FILE msvctlTargets.cmake
    DESTINATION ${MSVCTL_CMAKE_DIR})

configure_package_config_file(
    "${PROJECT_SOURCE_DIR}/cmake/msvctlConfig.cmake.in"
    "${PROJECT_BINARY_DIR}/msvctlConfig.cmake"
    INSTALL_DESTINATION ${MSVCTL_CMAKE_DIR})
# 0.x: a new minor version may break the API.
write_basic_package_version_file(
    "${PROJECT_BINARY_DIR}/msvctlConfigVersion.cmake"
    VERSION ${PROJECT_VERSION}
    COMPATIBILITY SameMinorVersion)
install(FILES
    "${PROJECT_BINARY_DIR}/msvctlConfig.cmake"
    "${PROJECT_BINARY_DIR}/msvctlConfigVersion.cmake"
    DESTINATION ${MSVCTL_CMAKE_DIR})
