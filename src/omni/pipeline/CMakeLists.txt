omni_layer(pipeline DEPS omni_stereo omni_detect omni_track omni_classify omni_io TEST_DEPS omni_sim omni_eval)
# detector.model "auto" also looks for the shipped model in the source tree's models/.
target_compile_definitions(omni_pipeline PRIVATE OMNI_MODELS_DIR="${CMAKE_SOURCE_DIR}/models")
