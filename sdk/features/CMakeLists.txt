# SURF features (Bay et al., CVIU 2008), written for Gridlight, plus the Oxford evaluation
# protocol that the tests and the benchmark programs share.
gridlight_add_library(gridlight_features
  SOURCES
    src/surf.cpp
    src/surf_options.cpp
    src/integral_image.cpp
    src/fast_hessian.cpp
    src/orientation.cpp
    src/descriptor.cpp
    src/turned_descriptors.cpp
    src/keypoint_cap.cpp
    src/evaluation.cpp
  PUBLIC_LINKS gridlight_core opencv_core opencv_features2d
  PRIVATE_LINKS opencv_imgproc Threads::Threads)

gridlight_add_test(surf_test
  SOURCES
    test/test_images.cpp
    test/surf_api_test.cpp
    test/surf_input_test.cpp
    test/surf_invariance_test.cpp
    test/surf_oxford_test.cpp
    test/evaluation_test.cpp
    test/turned_descriptors_test.cpp
  LINKS gridlight_features opencv_imgcodecs opencv_imgproc)

gridlight_add_benchmark(surf_benchmark
  SOURCES bench/surf_benchmark.cpp
  LINKS gridlight_features opencv_imgcodecs opencv_imgproc opencv_features2d)

gridlight_add_benchmark(surf_oxford_eval
  SOURCES bench/surf_oxford_eval.cpp
  LINKS gridlight_features opencv_imgcodecs opencv_imgproc opencv_features2d)
