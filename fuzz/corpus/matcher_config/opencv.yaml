backend: opencv
opencv: {}
