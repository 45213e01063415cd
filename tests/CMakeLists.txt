# Filled in as the module arrives.
add_subdirectory(oracle)
