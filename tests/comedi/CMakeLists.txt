# Tests of the rig backends without the hardware.
#
# armd_comedi_tests         the backend (armd_comedi) linked against the comedilib double
#                           (fake_comedilib.cpp) instead of libcomedi, with a fake /dev/jr3
#                           and a virtual clock; includes the full simulated training run.
# armd_comedi_alloc_tests   the same double with malloc interposed: read/write allocate nothing.
# armd_comedi_reallib_tests armd_comedi_real (the real libcomedi): the double's conversion
#                           functions agree with the real ones, and opening a missing
#                           device fails cleanly with a message naming it.
if(NOT TARGET armd_comedi)
  return()
endif()

set(ARMD_COMEDI_DOUBLE fake_comedilib.cpp fake_system.cpp)

add_executable(armd_comedi_tests
  ${ARMD_COMEDI_DOUBLE}
  test_comedi_settings.cpp
  test_comedi_backend.cpp
  test_jr3.cpp
  test_conversion_contract.cpp
  test_comedi_training.cpp
  test_rig_tools.cpp
)
target_link_libraries(armd_comedi_tests PRIVATE armd_comedi armd_sim GTest::gtest GTest::gtest_main)
target_compile_definitions(armd_comedi_tests PRIVATE ARMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(armd_comedi_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

add_executable(armd_comedi_alloc_tests
  ${ARMD_COMEDI_DOUBLE}
  ${PROJECT_SOURCE_DIR}/tests/runtime/alloc_counter.cpp
  test_comedi_no_allocation.cpp
)
target_include_directories(armd_comedi_alloc_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/runtime)
target_link_libraries(armd_comedi_alloc_tests PRIVATE armd_comedi armd_sim GTest::gtest GTest::gtest_main ${CMAKE_DL_LIBS})
target_compile_definitions(armd_comedi_alloc_tests PRIVATE ARMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(armd_comedi_alloc_tests DISCOVERY_TIMEOUT 60)

add_executable(armd_comedi_reallib_tests
  test_conversion_contract.cpp
  test_real_comedilib.cpp
)
target_link_libraries(armd_comedi_reallib_tests PRIVATE armd_comedi_real GTest::gtest GTest::gtest_main)
gtest_discover_tests(armd_comedi_reallib_tests DISCOVERY_TIMEOUT 60)
