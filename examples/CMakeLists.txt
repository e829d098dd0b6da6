# Each examples/NAME.c is a small program using the public API the way a user would. They
# run headless as tests (writing into the build folder).
file(GLOB examples CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
get_filename_component(MAREY_SHARED_DIR ${PROJECT_SOURCE_DIR}/../shared ABSOLUTE)
foreach(src ${examples})
  get_filename_component(name ${src} NAME_WE)
  add_executable(example_${name} ${src})
  target_compile_options(example_${name} PRIVATE ${MAREY_WARNINGS})
  target_link_libraries(example_${name} PRIVATE marey_umbrella_static)
  if(MAREY_TESTS)
    add_test(NAME example.${name} COMMAND example_${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(example.${name} PROPERTIES ENVIRONMENT "MAREY_SHARED=${MAREY_SHARED_DIR}" SKIP_RETURN_CODE 77)
  endif()
endforeach()
