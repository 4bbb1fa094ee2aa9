# detect: obstacle hypotheses. DEM clusters, cuboids, BorderScanner polygons, virtual laser scan.
omni_layer(detect DEPS omni_dem)
