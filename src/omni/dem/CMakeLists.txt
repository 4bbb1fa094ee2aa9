# dem: elevation grid, ground model, cell classification. Uses stereo/point_cloud.hpp, which is
# header-only, so it does not link omni_stereo.
omni_layer(dem DEPS omni_camera)
