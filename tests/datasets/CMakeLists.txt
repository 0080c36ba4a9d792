fge_add_test_suite(fge_datasets_tests
  SOURCES parts_test.cpp physics_test.cpp pile_test.cpp dataset_test.cpp bop_test.cpp bop_reader_test.cpp scaleout_test.cpp
  LIBS fge_datasets fge_opencv nlohmann_json::nlohmann_json)

# datasets/slurm/ on a real single-node Slurm cluster the test starts and stops (skipped, exit 77,
# where the daemons cannot start: not root, packages missing).
if(TARGET fge)
  add_test(NAME datasets.slurm_array_gen_and_merge
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/slurm_cluster_test.py $<TARGET_FILE:fge> ${PROJECT_SOURCE_DIR})
  set_tests_properties(datasets.slurm_array_gen_and_merge PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
endif()
