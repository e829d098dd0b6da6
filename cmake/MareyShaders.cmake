# The GLSL sources in shaders/ as C strings (const char mareyi_shader_NAME[]), written to
# `out`, so the renderer needs no files at run time. Used by the native build and by the
# WebAssembly one (web/CMakeLists.txt).
function(marey_generate_shaders out)
  file(GLOB shaders CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/shaders/*.glsl)
  set(c "/* generated from the GLSL files in shaders/ */\n")
  foreach(sh ${shaders})
    get_filename_component(shn ${sh} NAME_WE)
    file(READ ${sh} body)
    string(REPLACE "\\" "\\\\" body "${body}")
    string(REPLACE "\"" "\\\"" body "${body}")
    string(REPLACE "\n" "\\n\"\n\"" body "${body}")
    string(APPEND c "const char mareyi_shader_${shn}[] =\n\"${body}\";\n")
  endforeach()
  file(CONFIGURE OUTPUT ${out} CONTENT "${c}")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${shaders})
endfunction()
