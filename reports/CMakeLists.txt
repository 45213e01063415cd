# Filled in as the module arrives.
