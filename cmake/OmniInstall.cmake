# `cmake --install build [--prefix P]` (docs/api.md):
#   P/include/omni/<layer>/*.hpp        the layers' headers (omni_layer, cmake/OmniLayer.cmake)
#   P/lib/libomni_<layer>.a             the layers' static libraries
#   P/lib/cmake/omnistereo/             the CMake package: find_package(omnistereo)
#   P/bin/omnistereo                    the command-line tool
#   P/share/omnistereo/{models,scenarios,data}   the files it reads at run time
#                                       (core/shipped_files.hpp finds them beside the binary)
# Targets: omnistereo::omnistereo (every layer) and omnistereo::<layer> (omnistereo::pipeline,
# omnistereo::io, ...), each pulling the layers below it and the public dependencies, which the
# package's config finds again (find_dependency).
include(CMakePackageConfigHelpers)

# The umbrella target: every layer library.
add_library(omni_all INTERFACE)
omni_existing_layers(omni_all_layers)
target_link_libraries(omni_all INTERFACE ${omni_all_layers})
set_target_properties(omni_all PROPERTIES EXPORT_NAME omnistereo)
add_library(omnistereo::omnistereo ALIAS omni_all)
install(TARGETS omni_all EXPORT omnistereoTargets)

install(TARGETS omnistereo RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
set(OMNI_INSTALL_SHAREDIR ${CMAKE_INSTALL_DATADIR}/omnistereo)
install(DIRECTORY ${CMAKE_SOURCE_DIR}/models ${CMAKE_SOURCE_DIR}/scenarios ${CMAKE_SOURCE_DIR}/data
        DESTINATION ${OMNI_INSTALL_SHAREDIR})

set(OMNI_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/omnistereo)
install(EXPORT omnistereoTargets NAMESPACE omnistereo:: DESTINATION ${OMNI_INSTALL_CMAKEDIR})
configure_package_config_file(${CMAKE_SOURCE_DIR}/cmake/omnistereoConfig.cmake.in
  ${CMAKE_BINARY_DIR}/omnistereoConfig.cmake INSTALL_DESTINATION ${OMNI_INSTALL_CMAKEDIR}
  PATH_VARS OMNI_INSTALL_SHAREDIR)
# 0.x: a new minor version may break the API.
write_basic_package_version_file(${CMAKE_BINARY_DIR}/omnistereoConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/omnistereoConfig.cmake
              ${CMAKE_BINARY_DIR}/omnistereoConfigVersion.cmake
        DESTINATION ${OMNI_INSTALL_CMAKEDIR})

# The package from a user's side, in the suite (`make test`, so CI): install into a temporary
# prefix, the installed binary from an empty folder, examples/stream_obstacles built against the
# install only (scripts/check-install.sh). It installs the whole build: run after building all.
# Not in sanitizer builds: their libraries need the sanitizer runtime, which omni_flags links and
# the package does not pass on.
if(OMNI_BUILD_TESTS AND NOT OMNI_ASAN AND NOT OMNI_UBSAN AND NOT OMNI_FUZZ)
  add_test(NAME install.package
           COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/check-install.sh ${CMAKE_BINARY_DIR})
  set_tests_properties(install.package PROPERTIES TIMEOUT 300)
endif()
