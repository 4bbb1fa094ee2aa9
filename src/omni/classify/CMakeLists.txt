# classify: the obstacle classifier (the paper, section V): obstacle images cut from the left
# fisheye image, dense HOG-type descriptors, a k-means visual codebook, 25-region word histograms
# and two boosted classifiers (pedestrian, AGV).
omni_layer(classify DEPS omni_camera omni_boost omni_detect)
