"""The envbake command line (installed as envbake.cli): a thin click layer over the library."""
