# End-to-end tests: the built binaries (dogserve, dogctl, dog_make_recording), a real Prometheus
# and promtool, driven by Python scripts (standard library only). Each script picks free ports,
# bounds every wait and stops what it started. Label: e2e.

add_executable(check_replay_labels check_replay_labels.cc)
target_link_libraries(check_replay_labels
  PRIVATE dogctl_lib dog_wire dog_core_baseline dog_core_objects absl::strings)
set_target_properties(check_replay_labels PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)

include(${CMAKE_CURRENT_SOURCE_DIR}/DogPython.cmake)
set(_e2e ${CMAKE_CURRENT_SOURCE_DIR})

add_test(NAME e2e.dogctl_usage
         COMMAND ${DOG_PYTHON3} ${_e2e}/dogctl_usage_e2e.py --dogctl $<TARGET_FILE:dogctl>)
add_test(NAME e2e.render
         COMMAND ${DOG_PYTHON3} ${_e2e}/render_e2e.py --dogctl $<TARGET_FILE:dogctl>
                 --make-recording $<TARGET_FILE:dog_make_recording>)
set_tests_properties(e2e.dogctl_usage e2e.render PROPERTIES LABELS e2e TIMEOUT 120)

if(NOT TARGET dogserve)
  message(WARNING "tests/e2e: no dogserve target; the server end-to-end tests are not registered")
  return()
endif()

foreach(mode unary stream)
  add_test(NAME e2e.replay_baseline_${mode}
           COMMAND ${DOG_PYTHON3} ${_e2e}/replay_e2e.py --mode ${mode}
                   --dogserve $<TARGET_FILE:dogserve> --dogctl $<TARGET_FILE:dogctl>
                   --make-recording $<TARGET_FILE:dog_make_recording>
                   --checker $<TARGET_FILE:check_replay_labels>)
  set_tests_properties(e2e.replay_baseline_${mode} PROPERTIES LABELS e2e TIMEOUT 300)
endforeach()

# scripts/gpu_scaling.py, run on the cpu backend (its one device) with a fixture model.
add_test(NAME e2e.gpu_scaling_cpu
         COMMAND ${DOG_PYTHON3} ${_e2e}/gpu_scaling_e2e.py --dogserve $<TARGET_FILE:dogserve>
                 --dogctl $<TARGET_FILE:dogctl>
                 --fixture ${CMAKE_SOURCE_DIR}/tests/fixtures/models/alex_fcn4s_orient)
set_tests_properties(e2e.gpu_scaling_cpu PROPERTIES LABELS e2e TIMEOUT 300
                     ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")

# Clients (issue 7): label -> schemas/polygons/import round trip, eval vs dogtrain.evaluate,
# bench outputs, dataset encodings vs dogtrain.encoding, the CNN path with a fixture model. The
# scripts import the generated dog.v1 modules (fixture dog_python_stubs, tests/python) through
# client/python/dogclient; schemas/ holds the JSON Schemas they validate against.
set(_dog_bins --dogserve $<TARGET_FILE:dogserve> --dogctl $<TARGET_FILE:dogctl>
              --make-recording $<TARGET_FILE:dog_make_recording>)
add_test(NAME e2e.label COMMAND ${DOG_PYTHON3} ${_e2e}/label_e2e.py ${_dog_bins})
add_test(NAME e2e.eval_vs_dogtrain
         COMMAND ${DOG_PYTHON3} ${_e2e}/eval_e2e.py ${_dog_bins}
                 --training ${CMAKE_SOURCE_DIR}/training)
add_test(NAME e2e.bench COMMAND ${DOG_PYTHON3} ${_e2e}/bench_e2e.py ${_dog_bins})
add_test(NAME e2e.dataset_encoding
         COMMAND ${DOG_PYTHON3} ${_e2e}/dataset_encoding_e2e.py --dogctl $<TARGET_FILE:dogctl>
                 --make-recording $<TARGET_FILE:dog_make_recording>
                 --training ${CMAKE_SOURCE_DIR}/training)
add_test(NAME e2e.cnn_label_eval
         COMMAND ${DOG_PYTHON3} ${_e2e}/cnn_e2e.py ${_dog_bins}
                 --model-dir ${CMAKE_SOURCE_DIR}/tests/fixtures/models/alex_fcn4s_orient)
# Issue 5: a tiny model trained in PyTorch, exported, served by the engine: dogctl eval and
# dogtrain.evaluate agree within 0.1 percentage points.
add_test(NAME e2e.train_export_engine
         COMMAND ${DOG_PYTHON3} ${_e2e}/train_engine_e2e.py ${_dog_bins}
                 --training ${CMAKE_SOURCE_DIR}/training)
set_tests_properties(e2e.train_export_engine PROPERTIES
  LABELS "e2e;training" TIMEOUT 400 FIXTURES_REQUIRED dog_python_stubs
  ENVIRONMENT "DOG_PY_GEN=${DOG_PY_GEN};PYTHONDONTWRITEBYTECODE=1")
# The same with the shipped AlexNet's first layer (stride 2, then a 3 x 3/2 max pool; D20).
add_test(NAME e2e.train_export_engine_conv1_stride2
         COMMAND ${DOG_PYTHON3} ${_e2e}/train_engine_e2e.py ${_dog_bins}
                 --training ${CMAKE_SOURCE_DIR}/training --alex-conv1-stride 2)
set_tests_properties(e2e.train_export_engine_conv1_stride2 PROPERTIES
  LABELS "e2e;training" TIMEOUT 400 FIXTURES_REQUIRED dog_python_stubs
  ENVIRONMENT "DOG_PY_GEN=${DOG_PY_GEN};PYTHONDONTWRITEBYTECODE=1")
# Issue 5: training/pipeline.sh at toy sizes (simulate, shard, train, evaluate, error analysis,
# export, card), each step's artefacts checked.
add_test(NAME e2e.training_pipeline
         COMMAND ${DOG_PYTHON3} ${_e2e}/training_pipeline_e2e.py --bin $<TARGET_FILE_DIR:dogsim>
                 --source ${CMAKE_SOURCE_DIR})
set_tests_properties(e2e.training_pipeline PROPERTIES
  LABELS "e2e;training" TIMEOUT 300 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
set_tests_properties(e2e.label e2e.eval_vs_dogtrain e2e.bench e2e.dataset_encoding
                     e2e.cnn_label_eval PROPERTIES
  LABELS e2e TIMEOUT 60 FIXTURES_REQUIRED dog_python_stubs
  ENVIRONMENT "DOG_PY_GEN=${DOG_PY_GEN};PYTHONDONTWRITEBYTECODE=1")

find_program(DOG_PROMETHEUS prometheus)
find_program(DOG_PROMTOOL promtool)
if(NOT DOG_PROMETHEUS OR NOT DOG_PROMTOOL)
  message(WARNING "tests/e2e: prometheus/promtool not found (Debian package 'prometheus', "
                  "scripts/install-deps.sh); e2e.prometheus will fail")
endif()
add_test(NAME e2e.prometheus
         COMMAND ${DOG_PYTHON3} ${_e2e}/prometheus_e2e.py
                 --dogserve $<TARGET_FILE:dogserve> --dogctl $<TARGET_FILE:dogctl>
                 --make-recording $<TARGET_FILE:dog_make_recording>
                 --prometheus ${DOG_PROMETHEUS} --promtool ${DOG_PROMTOOL})
set_tests_properties(e2e.prometheus PROPERTIES LABELS e2e TIMEOUT 300)
