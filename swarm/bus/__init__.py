"""The only code that imports zenoh: keys, codec, session configuration, the node wrapper."""
