omni_layer(camera DEPS omni_core)
