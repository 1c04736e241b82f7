// The host of the gtest binaries' shared precompiled header (test/CMakeLists.txt, clic_test_pch):
// CMake compiles the header list into it; this file has nothing of its own.
