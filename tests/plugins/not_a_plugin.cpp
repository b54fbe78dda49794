// A shared library that is not a ShakeArray plugin (no entry point; tests/test_plugins.cpp).
extern "C" __attribute__((visibility("default"))) int not_a_plugin() { return 42; }
