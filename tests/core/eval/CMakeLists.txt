# core/eval known-answer tests (numbers from training/dogtrain/metrics.py on the same inputs).
dog_test(dog_core_eval_test SOURCES roc_test.cc evaluation_test.cc
         LIBS dog_core_eval dog_core_grid dog_test_util LABELS core)
