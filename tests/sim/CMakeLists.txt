# Simulator tests: small grids and few particles so the whole suite stays well under a minute.
dog_test(sim_geometry_sensor_test SOURCES geometry_sensor_test.cc LIBS dog_sim LABELS sim)
dog_test(sim_filter_test SOURCES filter_test.cc LIBS dog_sim dog_core_grid LABELS sim)
if(TARGET dog_sim_tools)
  dog_test(sim_recording_test SOURCES recording_test.cc
           LIBS dog_sim_tools dog_sim dog_core_io dog_proto LABELS sim)
endif()
