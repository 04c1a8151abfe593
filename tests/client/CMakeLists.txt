# Client library and dogctl unit tests (in-process echo server; no dogserve needed).
dog_test(dog_client_test SOURCES dog_client_test.cc LIBS dog_client LABELS grpc client)
dog_test(dogctl_support_test SOURCES flags_test.cc latency_stats_test.cc progress_test.cc
         LIBS dogctl_support LABELS client)
dog_test(dog_render_test SOURCES render_test.cc LIBS dog_render opencv_imgcodecs LABELS client)
dog_test(dogctl_replay_test SOURCES replay_test.cc frame_source_test.cc LIBS dogctl_lib dog_core_io
         LABELS grpc client)
# dogctl bench / label / eval / dataset pieces (no server needed).
dog_test(dogctl_tools_test SOURCES annotation_formats_test.cc bench_stats_test.cc eval_report_test.cc
         truth_planes_test.cc LIBS dogctl_tools LABELS client)
