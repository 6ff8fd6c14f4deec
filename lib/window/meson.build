# lib/window: append sources to lib_sources, public headers (lib/colorservo/) to lib_headers.
