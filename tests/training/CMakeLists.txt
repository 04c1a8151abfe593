# Python unit tests of the training pipeline (CPU only; Debian's python3-torch and numpy).
if(Python3_Interpreter_FOUND)
  add_test(NAME training.unit
           COMMAND ${Python3_EXECUTABLE} -m unittest discover -s ${CMAKE_CURRENT_SOURCE_DIR} -v)
  set_tests_properties(training.unit PROPERTIES
    ENVIRONMENT "PYTHONPATH=${CMAKE_SOURCE_DIR}/training;PYTHONDONTWRITEBYTECODE=1"
    LABELS "python;training" TIMEOUT 300)
endif()
