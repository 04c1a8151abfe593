dog_test(clustering_test SOURCES clustering_test.cc LIBS dog_core_objects LABELS unit)
dog_test(hull_test SOURCES hull_test.cc LIBS dog_core_objects LABELS unit)
dog_test(objects_test SOURCES objects_test.cc
         LIBS dog_core_objects dog_core_baseline dog_test_util LABELS unit)
