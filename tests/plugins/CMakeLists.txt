# The tests' compensator plugins (tests/test_plugins.cpp), built with the package's own
# function as a user builds one; the one that works is example 02 (examples/).
shakearray_add_compensator_plugin(test_plugin_throwing throwing.cpp)
shakearray_add_compensator_plugin(test_plugin_clash clash.cpp)
add_library(test_plugin_foreign MODULE foreign.cpp)
target_link_libraries(test_plugin_foreign PRIVATE ShakeArray::compensators)
set_target_properties(test_plugin_foreign PROPERTIES PREFIX "" CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
add_library(test_plugin_none MODULE not_a_plugin.cpp)
set_target_properties(test_plugin_none PROPERTIES PREFIX "")
