# omni_layer(NAME DEPS <targets...>)
# One static library per layer folder: every *.cpp that is not *_test.cpp goes into omni_<NAME>;
# every *_test.cpp goes into the test executable omni_<NAME>_test, registered with CTest under
# names prefixed by the layer ("ctest -R stereo").
# Installed (cmake/OmniInstall.cmake): the library as omnistereo::<NAME> in the export set
# omnistereoTargets, its headers (*.hpp, *.inl; not the test helpers testing.hpp, test_*.hpp)
# under include/omni/<NAME>/, so that `#include "omni/<NAME>/x.hpp"` works as in the source tree.
function(omni_layer name)
  cmake_parse_arguments(ARG "" "" "DEPS;TEST_DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  file(GLOB tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
  list(REMOVE_ITEM sources ${tests} "")
  if(sources)
    add_library(omni_${name} STATIC ${sources})
    target_include_directories(omni_${name} PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/src>
                                                   $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    # omni_flags (warnings, -march, sanitizers) is the project's own: not part of the package.
    target_link_libraries(omni_${name} PUBLIC ${ARG_DEPS} PRIVATE $<BUILD_INTERFACE:omni_flags>)
    target_compile_features(omni_${name} PUBLIC cxx_std_20)  # the headers are C++20
  else()  # a header-only layer
    add_library(omni_${name} INTERFACE)
    target_include_directories(omni_${name} INTERFACE $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/src>
                                                      $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    target_link_libraries(omni_${name} INTERFACE ${ARG_DEPS})
    target_compile_features(omni_${name} INTERFACE cxx_std_20)
  endif()
  add_library(omnistereo::${name} ALIAS omni_${name})
  set_target_properties(omni_${name} PROPERTIES EXPORT_NAME ${name})
  install(TARGETS omni_${name} EXPORT omnistereoTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  file(GLOB headers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.hpp
                                      ${CMAKE_CURRENT_SOURCE_DIR}/*.inl)
  list(FILTER headers EXCLUDE REGEX "/(testing|test_[^/]*)\\.hpp$")
  install(FILES ${headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/omni/${name})
  if(OMNI_BUILD_TESTS AND tests)
    add_executable(omni_${name}_test ${tests})
    target_link_libraries(omni_${name}_test PRIVATE omni_${name} ${ARG_TEST_DEPS} GTest::gtest
                                                    GTest::gmock GTest::gtest_main omni_flags)
    target_compile_definitions(omni_${name}_test PRIVATE
      OMNI_SOURCE_DIR="${CMAKE_SOURCE_DIR}" OMNI_DATA_DIR="${CMAKE_SOURCE_DIR}/data")
    gtest_discover_tests(omni_${name}_test TEST_PREFIX "${name}." DISCOVERY_TIMEOUT 60
                         PROPERTIES ENVIRONMENT "OMNI_TEST_TMP=${CMAKE_BINARY_DIR}/test-tmp")
  endif()
endfunction()

# omni_existing_layers(VAR): the layer libraries that exist, lowest first (for executables that
# link everything: the CLI and the benchmarks).
function(omni_existing_layers var)
  set(out)
  foreach(layer IN LISTS OMNI_LAYERS)
    if(TARGET omni_${layer})
      list(APPEND out omni_${layer})
    endif()
  endforeach()
  set(${var} ${out} PARENT_SCOPE)
endfunction()
