# Configuration loading at init (cv::FileStorage YAML). Lives in app/ because OpenCV's parser
# reports errors by exception, which algo/ is built without; everything here runs before the loop.
kestrel_add_module(kestrel_app_config LAYER app SOURCES calibration.cpp DEPS kestrel_algo_camera opencv_core)
