add_subdirectory(gridlight)
if(TARGET gridlight_capi)
  add_subdirectory(gridlight-ar)
endif()
