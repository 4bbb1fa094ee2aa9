# track: persistent identities and ground velocities for any obstacle list (the paper, section IV):
# gated one-to-one association, ICP between consecutive contours, a constant-velocity Kalman filter
# per track, track life cycle, in the world frame from the ego poses.
omni_layer(track DEPS omni_detect)
