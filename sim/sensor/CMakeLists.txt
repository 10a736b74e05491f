# sparksim_sensor: the camera's sensor and image signal processor after the ray tracer: the
# photosite mosaic's noise, fixed pattern and ADC, demosaicing, the downscale and the tone
# curve (docs/camera.md, "Sensor"); the tone curve and sRGB encoding the renderer shares.
add_library(sparksim_sensor
  src/sensor.cc
  src/sensor_options.cc
  src/tone.cc
)
target_include_directories(sparksim_sensor PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sparksim_sensor PUBLIC sparksim_core sparksim_geometry
                                      PRIVATE opencv_imgproc TBB::tbb)
