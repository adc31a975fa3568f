"""Files in and out: containers and codecs (DDS, KTX2, OpenEXR, HDR, PNG, SH JSON).

Modules here turn bytes into arrays and arrays into bytes, and write atomically; none of them
computes a texel.
"""
