omni_layer(stereo DEPS omni_rectify)
