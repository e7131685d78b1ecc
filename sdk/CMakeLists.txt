# The SDK core, one target per module, in dependency order. A module joins the build once its
# folder has a CMakeLists.txt; GRIDLIGHT_SKIP_MODULES leaves some out (for partial builds).
foreach(module core geometry mesh calibration sim structured_light features tracking)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt AND NOT module IN_LIST GRIDLIGHT_SKIP_MODULES)
    add_subdirectory(${module})
  endif()
endforeach()
# Projector-camera calibration needs the structured-light decoder, so it comes after it.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/calibration/procam/CMakeLists.txt AND NOT procam IN_LIST GRIDLIGHT_SKIP_MODULES
   AND TARGET gridlight_structured_light)
  include(${CMAKE_CURRENT_SOURCE_DIR}/calibration/procam/module.cmake OPTIONAL)
endif()
