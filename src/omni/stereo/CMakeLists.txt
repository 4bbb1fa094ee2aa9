# Tests also render simulator clips (ground-truth depth); the library itself never links sim.
omni_layer(stereo DEPS omni_rectify TEST_DEPS omni_sim)
