dog_test(nuss_baseline_test SOURCES nuss_baseline_test.cc
         LIBS dog_core_baseline dog_core_grid dog_test_util LABELS unit)
