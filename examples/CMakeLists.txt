# Each examples/NAME.c is a small program using the public API the way a user would. They
# run headless as tests (writing into the build folder).
#
# Each links the one tier it needs, static, so that an example using marey-core alone
# proves that marey-core is enough: it would not link if it called into another tier.
# An example not listed links the umbrella.
set(MAREY_EXAMPLE_TIER_curves core)
set(MAREY_EXAMPLE_TIER_quaternions core)
set(MAREY_EXAMPLE_TIER_skeleton core)
set(MAREY_EXAMPLE_TIER_skinning core)
set(MAREY_EXAMPLE_TIER_skin_order core)
set(MAREY_EXAMPLE_TIER_deformers io)   # the lattice is saved as JSON
set(MAREY_EXAMPLE_TIER_ik io)          # the robot comes from URDF
set(MAREY_EXAMPLE_TIER_rig io)         # the rigged mesh is written as glTF

file(GLOB examples CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
get_filename_component(MAREY_SHARED_DIR ${PROJECT_SOURCE_DIR}/../shared ABSOLUTE)
foreach(src ${examples})
  get_filename_component(name ${src} NAME_WE)
  if(DEFINED MAREY_EXAMPLE_TIER_${name})
    set(lib marey_${MAREY_EXAMPLE_TIER_${name}}_static)
  else()
    set(lib marey_umbrella_static)
  endif()
  if(NOT TARGET ${lib})
    continue()
  endif()
  add_executable(example_${name} ${src})
  target_compile_options(example_${name} PRIVATE ${MAREY_WARNINGS})
  target_link_libraries(example_${name} PRIVATE ${lib})
  if(MAREY_TESTS)
    add_test(NAME example.${name} COMMAND example_${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(example.${name} PROPERTIES ENVIRONMENT "MAREY_SHARED=${MAREY_SHARED_DIR}" SKIP_RETURN_CODE 77)
  endif()
endforeach()
