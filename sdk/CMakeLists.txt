# The SDK core, one target per module, in dependency order. A module joins the build once its
# folder has a CMakeLists.txt; GRIDLIGHT_SKIP_MODULES leaves some out (for partial builds).
foreach(module core geometry mesh calibration sim structured_light features tracking)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt AND NOT module IN_LIST GRIDLIGHT_SKIP_MODULES)
    add_subdirectory(${module})
  endif()
endforeach()
# Projector-camera calibration needs the structured-light decoder, which itself needs
# calibration's rig files: it joins after the loop.
if(TARGET gridlight_structured_light AND NOT procam IN_LIST GRIDLIGHT_SKIP_MODULES)
  add_subdirectory(calibration/procam)
endif()
