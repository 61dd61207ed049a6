"""Files and values at terra's edges: the input schema, readers, bundled data, overrides."""
