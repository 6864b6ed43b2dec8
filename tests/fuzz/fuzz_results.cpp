// libFuzzer target: any byte string given to the reader of `vpod eval`'s results lines (what
// `vpod eval merge` reads from other machines) either gives a record or throws
// std::invalid_argument; a record writes back to the same line, and the ROC of any record is
// computed without fault.
#include "vpod/eval_record.hpp"

#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <stdexcept>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const nlohmann::json line = nlohmann::json::parse(data, data + size, nullptr, false);
    if (line.is_discarded()) return 0;
    try {
        const vpod::ScanRecord record = vpod::cli::scan_record_from_json(line);
        const nlohmann::json written = vpod::cli::scan_record_json(record);
        if (vpod::cli::scan_record_json(vpod::cli::scan_record_from_json(written)) != written) __builtin_trap();
        vpod::RocAccumulator accumulator;
        accumulator.add(record);
        accumulator.add(record);
        const vpod::EvaluationSummary summary = accumulator.summary();
        for (const vpod::MethodSummary& method : summary.methods)
            if (!(method.auc >= 0 && method.auc <= 1)) __builtin_trap();
    } catch (const std::invalid_argument&) {
    }
    return 0;
}
