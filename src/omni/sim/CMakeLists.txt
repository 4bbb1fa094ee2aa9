omni_layer(sim DEPS omni_io omni_camera omni_core)
