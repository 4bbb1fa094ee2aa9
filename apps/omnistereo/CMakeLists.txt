# The CLI: one file a subcommand (cmd_*.cpp), each registering itself with the command registry.
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(omnistereo ${cli_sources})
set(cli_layers)
foreach(layer IN LISTS OMNI_LAYERS)
  if(TARGET omni_${layer})
    list(APPEND cli_layers omni_${layer})
  endif()
endforeach()
target_link_libraries(omnistereo PRIVATE ${cli_layers} CLI11::CLI11 nlohmann_json::nlohmann_json
                                         omni_flags)
