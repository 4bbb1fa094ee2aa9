omni_layer(viz DEPS omni_io omni_eval)
