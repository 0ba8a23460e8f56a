// SPDX-License-Identifier: Apache-2.0
// The owner of the tests' precompiled header (tests/CMakeLists.txt): an empty
// test executable (GoogleTest's main runs no test).
