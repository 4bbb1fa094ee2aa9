omni_layer(io DEPS omni_camera nlohmann_json::nlohmann_json)
