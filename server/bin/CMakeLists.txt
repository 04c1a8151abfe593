# dogserve: the server executable (build/bin/dogserve).
add_executable(dogserve main.cc)
target_link_libraries(dogserve PRIVATE dog_server)
