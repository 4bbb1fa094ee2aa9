omni_layer(sim DEPS omni_io omni_camera omni_core)
# Built-in scenarios are looked up here when no installed copy is found (scenario.cpp).
target_compile_definitions(omni_sim PRIVATE OMNI_SCENARIO_DIR="${CMAKE_SOURCE_DIR}/scenarios")
