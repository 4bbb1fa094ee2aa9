omni_layer(pipeline DEPS omni_stereo omni_detect omni_track omni_classify omni_io TEST_DEPS omni_sim omni_eval)
