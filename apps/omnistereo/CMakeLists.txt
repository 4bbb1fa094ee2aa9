# The CLI: one file a subcommand (cmd_*.cpp), each registering itself with the command registry.
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)  # not test/
add_executable(omnistereo ${cli_sources})
omni_existing_layers(cli_layers)
target_link_libraries(omnistereo PRIVATE ${cli_layers} CLI11::CLI11 nlohmann_json::nlohmann_json
                                         omni_flags)

# End-to-end tests of the command line: they run the built binary.
if(OMNI_BUILD_TESTS)
  file(GLOB cli_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/*_test.cpp)
  add_executable(omni_cli_test ${cli_tests})
  target_link_libraries(omni_cli_test PRIVATE omni_io omni_detect nlohmann_json::nlohmann_json GTest::gtest
                                              GTest::gtest_main omni_flags)
  target_compile_definitions(omni_cli_test PRIVATE OMNISTEREO_BIN="$<TARGET_FILE:omnistereo>"
    OMNI_SOURCE_DIR="${CMAKE_SOURCE_DIR}" OMNI_DATA_DIR="${CMAKE_SOURCE_DIR}/data")
  add_dependencies(omni_cli_test omnistereo)
  gtest_discover_tests(omni_cli_test TEST_PREFIX "cli." DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT "OMNI_TEST_TMP=${CMAKE_BINARY_DIR}/test-tmp")
  # The examples of the README and the user docs, each file in order from an empty folder, on a
  # short clip (issue 19): every sh block of them. docs/api.md's need a build tree and are checked
  # by install.package.
  foreach(doc README.md docs/calibration.md docs/own-rig.md docs/evaluation.md)
    string(REGEX REPLACE "^docs/|\\.md$" "" doc_name "${doc}")
    add_test(NAME examples.${doc_name}
             COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/check-readme.sh $<TARGET_FILE_DIR:omnistereo>
                     ${CMAKE_SOURCE_DIR}/${doc})
    set_tests_properties(examples.${doc_name} PROPERTIES TIMEOUT 600)
  endforeach()
  # The HTML report in a real browser engine (headless Chromium; skipped without one).
  add_test(NAME report.browser
           COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/check-report.sh $<TARGET_FILE_DIR:omnistereo>)
  set_tests_properties(report.browser PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
endif()
