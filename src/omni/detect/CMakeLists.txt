# detect: obstacle hypotheses. DEM clusters, cuboids, BorderScanner polygons, virtual laser scan;
# ACF channels and the sliding-window pedestrian detector (boosted model), 2D -> 3D cuboids.
omni_layer(detect DEPS omni_dem omni_boost)
