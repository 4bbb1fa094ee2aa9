omni_layer(eval DEPS omni_io)
