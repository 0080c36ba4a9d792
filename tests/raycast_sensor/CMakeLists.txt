fge_add_test_suite(fge_raycast_sensor_tests
  SOURCES sensor_test.cpp hole_filling_test.cpp io_test.cpp
  LIBS fge_raycast_sensor fge_opencv nlohmann_json::nlohmann_json)
