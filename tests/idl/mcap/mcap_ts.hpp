// The old names of helmtune_test_support's run, quote and ensure_mcap_core, for the suites
// that have not moved onto the library yet (tests/e2e/agent).
#pragma once

#include "helmtune/test_support/mcap_core.hpp"
#include "helmtune/test_support/shell.hpp"

namespace helmtune::mcap_ts {

using helmtune::test_support::ensure_mcap_core;
using helmtune::test_support::quote;
using helmtune::test_support::run;

}  // namespace helmtune::mcap_ts
