omni_layer(rectify DEPS omni_camera)
