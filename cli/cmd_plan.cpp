// `ttfit plan PLAN.yaml [--out F.csv]`: expands a stepped multi-sine test plan into its table
// of records (one CSV row per operating point and record: tones and phases), to stdout or to a
// file written atomically. Bad plans exit 2 with a one-line "file:line: key: problem".
#include "cli/checks.hpp"
#include "cli/command.hpp"
#include "estimation/signal/test_plan.hpp"

#include <fmt/core.h>

#include <cstdio>
#include <memory>
#include <string>

namespace ttfit::cli {
namespace {

struct PlanOptions {
  std::string plan_path;
  std::string out_path;
};

CommandAction SetupPlan(CLI::App& sub) {
  auto opts = std::make_shared<PlanOptions>();
  sub.add_option("plan", opts->plan_path, "test plan (PLAN.yaml, see docs/plan_format.md)")->required();
  sub.add_option("--out,-o", opts->out_path, "write the CSV here (atomically) instead of stdout");
  return [opts]() -> int {
    CheckOutputFile("--out", opts->out_path, {".csv"});
    const signal::TestPlan plan = signal::LoadTestPlan(opts->plan_path);
    if (opts->out_path.empty()) {
      const std::string csv = signal::FormatPlanCsv(plan);
      std::fwrite(csv.data(), 1, csv.size(), stdout);
      std::fflush(stdout);
    } else {
      signal::WritePlanCsv(plan, opts->out_path);
      if (plan.point_records.empty()) {
        std::fprintf(stderr, "ttfit plan: %zu points x %zu records (%zu frequencies, %d tones per record) -> %s\n",
                     plan.points.size(), plan.records.size(), plan.frequencies_Hz.size(),
                     plan.tones_per_record, opts->out_path.c_str());
      } else {  // explicit records that differ per point
        std::size_t rows = 0;
        for (const auto& records : plan.point_records) rows += records.size();
        std::fprintf(stderr,
                     "ttfit plan: %zu points, %zu records in all, per point (%zu frequencies, at most %d tones per "
                     "record) -> %s\n",
                     plan.points.size(), rows, plan.frequencies_Hz.size(), plan.tones_per_record,
                     opts->out_path.c_str());
      }
    }
    return kExitOk;
  };
}

const RegisterCommand kRegisterPlan{"plan", "expand a stepped multi-sine test plan (PLAN.yaml) into its records (CSV)",
                                    SetupPlan};

}  // namespace
}  // namespace ttfit::cli
