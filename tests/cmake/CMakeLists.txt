# find_package(qlasim) from an installed tree: a ten-line consumer project built in a temporary folder.
add_test(NAME cmake_consumer
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/consumer_test.sh ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/consumer)
set_tests_properties(cmake_consumer PROPERTIES TIMEOUT 300
                     PASS_REGULAR_EXPRESSION "bell 0\\.500 0\\.000 0\\.000 0\\.500; register [1-9][0-9]* gates")
