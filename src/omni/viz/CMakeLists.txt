omni_layer(viz DEPS omni_io)
