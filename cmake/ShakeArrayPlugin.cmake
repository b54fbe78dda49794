# shakearray_add_compensator_plugin(NAME SOURCE...): a compensator plugin, a MODULE library
# of the sources and the package's entry point (compensators/framework/plugin.hpp), linked
# against ShakeArray::compensators, every symbol hidden but the entry point. Load it with
# `shakearray SUBCOMMAND --plugin path/to/NAME.so`, [plugins] load = [...] or
# SHAKEARRAY_PLUGIN_PATH (docs/plugins.md).
function(shakearray_add_compensator_plugin name)
  if(NOT ARGN)
    message(FATAL_ERROR "shakearray_add_compensator_plugin(${name}) needs its source files")
  endif()
  add_library(${name} MODULE ${ARGN} "${CMAKE_CURRENT_FUNCTION_LIST_DIR}/shakearray_plugin_entry.cpp")
  target_link_libraries(${name} PRIVATE ShakeArray::compensators)
  target_compile_features(${name} PRIVATE cxx_std_20)
  set_target_properties(${name} PROPERTIES PREFIX "" CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  # The package's static libraries inside the plugin export nothing either: one symbol out.
  target_link_options(${name} PRIVATE "LINKER:--exclude-libs,ALL")
endfunction()
