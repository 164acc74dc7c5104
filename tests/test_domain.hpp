// DDS domain ids for tests: each DDS test uses its own k (1..23) so that CTest may run them in
// parallel, and each build tree its own base (ROLESWAP_TEST_DOMAIN_SLOT, from the tree's path), so
// that two checkouts testing at once on one host never hear each other's teams.
#pragma once

#ifndef ROLESWAP_TEST_DOMAIN_BASE
#error "ROLESWAP_TEST_DOMAIN_BASE is set by roleswap_add_test (tests/CMakeLists.txt)"
#endif

/// Test k's domain id in this build tree. Taken so far: 1-7 transport process tests, 8-9 in-process,
/// 10-15 security, 16-17 simulator DDS mode.
constexpr int test_domain(int k) { return ROLESWAP_TEST_DOMAIN_BASE + k; }
static_assert(ROLESWAP_TEST_DOMAIN_BASE + 23 < 230, "Cyclone's port range ends near domain id 230");
