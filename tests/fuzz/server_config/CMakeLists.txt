# bytes -> dogserve's YAML config parser (ApplyYamlConfig: every key, the models: list,
# model-defaults, security keys) -> CheckConfig. Must never crash; every error names a key.
dog_fuzzer(server_config_fuzzer server_config_fuzzer.cc ${CMAKE_CURRENT_SOURCE_DIR}/corpus
           LIBS dog_server)
