// Chi-squared top-k search, vpod at 1 and 2 threads (bench/support/histogram_search_cases.hpp).

#include "support/histogram_search_cases.hpp"

namespace {

const bool registered = [] {
    vpod::bench::register_vpod_top_k_benchmarks();
    return true;
}();

}  // namespace
