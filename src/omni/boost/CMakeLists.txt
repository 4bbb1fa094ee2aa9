# boost: AdaBoost over small decision trees (training on quantised features, float inference,
# soft cascade, model file). Used by the window detector and the obstacle classifier.
omni_layer(boost DEPS omni_core nlohmann_json::nlohmann_json)
