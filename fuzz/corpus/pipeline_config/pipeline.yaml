stereo:
  matcher:
    backend: sgm
    sgm: {median: 3}
  cloud: {min_confidence: 0.6}
weak_ground_confidence: 0.1
dem: {obstacle_sigmas: 8.0}
