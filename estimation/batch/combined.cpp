// The combined tables of a batch (batch.hpp WriteCombined, docs/batch.md): read from the job
// folders' fit.json and job.json, so a rerun that skipped some jobs still gives whole tables.
#include "common/atomic_file.hpp"
#include "common/output_folder.hpp"
#include "estimation/batch/batch.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>

namespace ttfit::batch {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

std::optional<json> ReadJson(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) return std::nullopt;
  try {
    return json::parse(std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()));
  } catch (const json::exception&) {
    return std::nullopt;
  }
}

std::optional<double> Num(const json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number()) return std::nullopt;
  return it->get<double>();
}

std::string Csv(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string o = "\"";
  for (char c : s) o += c == '"' ? std::string("\"\"") : std::string(1, c);
  return o + "\"";
}
std::string Md(const std::string& s) {
  std::string o;
  for (char c : s) o += c == '|' ? std::string("\\|") : (c == '\n' || c == '\r') ? std::string(" ") : std::string(1, c);
  return o;
}
// A file name from a table's name: letters, digits and "_.-" kept, anything else '_'.
std::string Slug(const std::string& s) {
  std::string o;
  for (unsigned char c : s) o += std::isalnum(c) || c == '_' || c == '.' || c == '-' ? static_cast<char>(c) : '_';
  return o;
}
std::string Cell(std::optional<double> v, const char* f = "{:.10g}") { return v ? fmt::format(fmt::runtime(f), *v) : ""; }

struct JobData {
  std::string id, status, reason;
  std::optional<json> fit, job;
};

struct ParamRow {
  std::string name, unit;
  std::map<std::string, json> by_job;  // job id -> fit.json's entry
};

std::string Flags(const json& p) {
  std::string f;
  if (p.contains("flags") && p["flags"].is_array()) {
    for (const json& x : p["flags"]) f += (f.empty() ? "" : ", ") + x.get<std::string>();
  }
  return f;
}

std::string MdTable(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows) {
  std::string s = "|";
  for (const auto& h : header) s += " " + Md(h) + " |";
  s += "\n|";
  for (size_t i = 0; i < header.size(); ++i) s += i < 2 ? "---|" : "---:|";
  s += "\n";
  for (const auto& r : rows) {
    s += "|";
    for (const auto& c : r) s += " " + Md(c) + " |";
    s += "\n";
  }
  return s;
}

}  // namespace

std::string WriteCombined(const BatchConfig& config, const std::string& dir_text, const BatchOutcome& outcome) {
  const fs::path dir(dir_text);
  std::vector<JobData> jobs;
  for (const JobOutcome& o : outcome.jobs) {
    JobData d;
    d.id = o.spec.id;
    const fs::path jd = dir / "jobs" / o.spec.id;
    d.job = ReadJson(jd / "job.json");
    // a folder from other inputs (an earlier run's, left by an interrupted or failed one) is not
    // this job's result: its numbers stay out of the tables
    if (d.job && d.job->value("inputs_sha256", "") != o.inputs_sha256) d.job.reset();
    if (d.job) d.fit = ReadJson(jd / "fit.json");
    d.status = d.job ? d.job->value("status", "") : (o.status == JobStatus::NotRun ? "not run" : ToString(o.status));
    if (o.status == JobStatus::Interrupted || o.status == JobStatus::Failed) d.status = ToString(o.status);
    d.reason = d.job && o.status != JobStatus::Failed ? d.job->value("reason", "") : o.reason;
    jobs.push_back(std::move(d));
  }
  // parameters: rows in order of first appearance, one per (name, unit)
  std::vector<ParamRow> params;
  std::map<std::string, std::vector<std::tuple<double, std::string, json>>> tables;  // prefix -> (rpm, job, entry)
  for (const JobData& d : jobs) {
    if (!d.fit || !d.fit->contains("parameters")) continue;
    std::vector<std::string> order;
    if (d.fit->contains("correlation") && (*d.fit)["correlation"].contains("parameters")) {
      for (const json& n : (*d.fit)["correlation"]["parameters"]) order.push_back(n.get<std::string>());
    }
    for (const auto& [name, v] : (*d.fit)["parameters"].items()) {
      if (std::find(order.begin(), order.end(), name) == order.end()) order.push_back(name);
    }
    for (const std::string& name : order) {
      const json& p = (*d.fit)["parameters"][name];
      const std::string unit = p.value("unit", "");
      auto it = std::find_if(params.begin(), params.end(), [&](const ParamRow& r) { return r.name == name && r.unit == unit; });
      if (it == params.end()) {
        params.push_back({name, unit, {}});
        it = params.end() - 1;
      }
      it->by_job[d.id] = p;
      if (auto rpm = Num(p, "knot_rpm")) tables[name.substr(0, name.find('['))].emplace_back(*rpm, d.id, p);
    }
  }
  std::vector<std::string> ids;
  for (const JobData& d : jobs) ids.push_back(d.id);

  // parameters.csv: rows = parameters, per job value, std error, flags
  std::string csv = "parameter,unit";
  for (const auto& id : ids) csv += "," + Csv(id) + "," + Csv(id + "_std_error") + "," + Csv(id + "_flags");
  csv += "\n";
  std::vector<std::vector<std::string>> md_rows;
  json jparams = json::array();
  for (const ParamRow& r : params) {
    csv += Csv(r.name) + "," + Csv(r.unit);
    std::vector<std::string> md = {r.name, r.unit};
    json values = json::object();
    for (const auto& id : ids) {
      const auto it = r.by_job.find(id);
      if (it == r.by_job.end()) {
        csv += ",,,";
        md.emplace_back("");
        continue;
      }
      const auto v = Num(it->second, "value"), se = Num(it->second, "std_error");
      const std::string flags = Flags(it->second);
      csv += "," + Cell(v) + "," + Cell(se) + "," + Csv(flags);
      md.push_back(Cell(v, "{:.4g}") + (se ? " ± " + Cell(se, "{:.2g}") : "") + (flags.empty() ? "" : " (" + flags + ")"));
      values[id] = {{"value", v ? json(*v) : json(nullptr)}, {"std_error", se ? json(*se) : json(nullptr)},
                    {"flags", it->second.value("flags", json::array())}};
    }
    csv += "\n";
    md_rows.push_back(md);
    jparams.push_back({{"name", r.name}, {"unit", r.unit}, {"values", values}});
  }
  std::vector<std::string> header = {"parameter", "unit"};
  header.insert(header.end(), ids.begin(), ids.end());
  const std::string params_md = MdTable(header, md_rows);

  // modal_errors.csv: one row per job and point
  std::string mcsv = "hardware,point,speed_rpm,fn_test_Hz,fn_model_Hz,fn_error_pct,zeta_test,zeta_model,zeta_error_pct,fn,zeta\n";
  std::vector<std::vector<std::string>> mrows;
  json jmodal = json::array();
  for (const JobData& d : jobs) {
    if (!d.fit || !d.fit->contains("modal")) continue;
    for (const json& m : (*d.fit)["modal"]) {
      const auto pass = [&](const char* k) { return m.contains(k) && m[k].is_boolean() ? (m[k].get<bool>() ? "pass" : "fail") : ""; };
      mcsv += fmt::format("{},{},{},{},{},{},{},{},{},{},{}\n", Csv(d.id), Csv(m.value("point", "")), Cell(Num(m, "speed_rpm")),
                          Cell(Num(m, "fn_test_Hz")), Cell(Num(m, "fn_model_Hz")), Cell(Num(m, "fn_error_pct")),
                          Cell(Num(m, "zeta_test")), Cell(Num(m, "zeta_model")), Cell(Num(m, "zeta_error_pct")), pass("fn_pass"),
                          pass("zeta_pass"));
      mrows.push_back({d.id, m.value("point", ""), Cell(Num(m, "fn_test_Hz"), "{:.3f}"), Cell(Num(m, "fn_model_Hz"), "{:.3f}"),
                       Cell(Num(m, "fn_error_pct"), "{:+.2f}"), Cell(Num(m, "zeta_test"), "{:.4f}"),
                       Cell(Num(m, "zeta_model"), "{:.4f}"), Cell(Num(m, "zeta_error_pct"), "{:+.2f}"),
                       std::string(pass("fn_pass")) + " / " + pass("zeta_pass")});
      json row = m;
      row["hardware"] = d.id;
      jmodal.push_back(row);
    }
  }
  const std::string modal_md = MdTable({"hardware", "point", "fn test (Hz)", "fn model (Hz)", "fn err (%)", "ζ test", "ζ model",
                                        "ζ err (%)", "fn / ζ"},
                                       mrows);

  // each fitted speed table across the hardware: rows = knot speeds
  json jtables = json::array();
  std::vector<std::pair<std::string, std::string>> table_files;  // name, markdown
  for (auto& [prefix, knots] : tables) {
    std::sort(knots.begin(), knots.end(), [](const auto& a, const auto& b) { return std::get<0>(a) < std::get<0>(b); });
    std::vector<double> speeds;
    for (const auto& k : knots) {
      if (std::none_of(speeds.begin(), speeds.end(), [&](double s) { return std::abs(s - std::get<0>(k)) < 1e-6; })) speeds.push_back(std::get<0>(k));
    }
    std::vector<std::string> tids;
    for (const auto& id : ids) {
      if (std::any_of(knots.begin(), knots.end(), [&](const auto& k) { return std::get<1>(k) == id; })) tids.push_back(id);
    }
    std::string unit;
    std::string tcsv = "speed_rpm";
    for (const auto& id : tids) tcsv += "," + Csv(id) + "," + Csv(id + "_std_error");
    tcsv += "\n";
    std::vector<std::vector<std::string>> trows;
    json values = json::object();
    for (const auto& id : tids) values[id] = json::array();
    for (double s : speeds) {
      tcsv += fmt::format("{:.10g}", s);
      std::vector<std::string> row = {fmt::format("{:g}", s)};
      for (const auto& id : tids) {
        const auto k = std::find_if(knots.begin(), knots.end(),
                                    [&](const auto& x) { return std::get<1>(x) == id && std::abs(std::get<0>(x) - s) < 1e-6; });
        if (k == knots.end()) {
          tcsv += ",,";
          row.emplace_back("");
          values[id].push_back(nullptr);
          continue;
        }
        const json& p = std::get<2>(*k);
        unit = p.value("unit", unit);
        tcsv += "," + Cell(Num(p, "value")) + "," + Cell(Num(p, "std_error"));
        row.push_back(Cell(Num(p, "value"), "{:.4g}") + (Num(p, "std_error") ? " ± " + Cell(Num(p, "std_error"), "{:.2g}") : ""));
        values[id].push_back({{"value", p["value"]}, {"std_error", p.value("std_error", json(nullptr))}});
      }
      tcsv += "\n";
      trows.push_back(row);
    }
    std::vector<std::string> th = {"speed (rpm)"};
    th.insert(th.end(), tids.begin(), tids.end());
    const std::string tmd = MdTable(th, trows);
    WriteFileAtomically((dir / ("table_" + Slug(prefix) + ".csv")).string(), tcsv);
    WriteFileAtomically((dir / ("table_" + Slug(prefix) + ".md")).string(), "# " + prefix + " (" + unit + ") across the hardware\n\n" + tmd);
    table_files.emplace_back(prefix + " (" + unit + ")", tmd);
    jtables.push_back({{"prefix", prefix}, {"unit", unit}, {"speeds_rpm", speeds}, {"values", values}});
  }

  // tables an earlier run of this batch wrote (its manifest lists them) that this one has no
  // more (a job left the batch); no other file of DIR is ever removed
  if (const std::optional<json> old = ReadJson(dir / "manifest.json"); old && old->value("command", "") == "batch") {
    for (const json& f : old->value("files", json::array())) {
      if (!f.is_string()) continue;
      const fs::path p(f.get<std::string>());
      const std::string name = p.filename().string();
      if (p.has_parent_path() || name.rfind("table_", 0) != 0 || (p.extension() != ".csv" && p.extension() != ".md")) continue;
      const std::string slug = p.stem().string().substr(6);
      std::error_code ec;
      if (std::none_of(tables.begin(), tables.end(), [&](const auto& t) { return Slug(t.first) == slug; })) fs::remove(dir / p, ec);
    }
  }

  // batch.json and the summary
  json jjobs = json::array();
  std::vector<std::vector<std::string>> srows;
  std::string diag_md;
  for (size_t i = 0; i < jobs.size(); ++i) {
    const JobData& d = jobs[i];
    const JobOutcome& o = outcome.jobs[i];
    json j = {{"id", d.id}, {"calib", o.spec.calib}, {"dataset", o.spec.dataset}, {"status", d.status},
              {"this_run", ToString(o.status)}, {"reason", d.reason}, {"folder", "jobs/" + d.id},
              {"seconds", d.job ? d.job->value("seconds", json(nullptr)) : json(nullptr)}};
    std::string rms;
    if (d.job) {
      j["rms_error_db"] = d.job->value("rms_error_db", json(nullptr));
      j["targets_met"] = d.job->value("targets_met", json(nullptr));
      if (d.job->contains("diagnosis")) {
        j["diagnosis"] = (*d.job)["diagnosis"];
        diag_md += "- **" + d.id + "**: " + (*d.job)["diagnosis"].value("verdict", "") + "\n";
      }
      if (auto r = Num(*d.job, "rms_error_db")) rms = fmt::format("{:.4f}", *r);
    }
    jjobs.push_back(j);
    const std::string targets = j.contains("targets_met") && j["targets_met"].is_boolean() ? (j["targets_met"].get<bool>() ? "met" : "missed") : "";
    srows.push_back({d.id, d.status + (o.status == JobStatus::UpToDate ? " (up to date)" : ""), rms, targets, d.reason});
  }
  json b = {{"format", "ttfit-batch"}, {"version", 1}, {"name", config.name}, {"source", config.source},
            {"polish", config.polish}, {"seconds", outcome.seconds}, {"interrupted", outcome.interrupted},
            {"failures", outcome.failures()}, {"jobs", jjobs}, {"parameters", jparams}, {"modal", jmodal}, {"tables", jtables}};
  std::string summary = "# Batch " + config.name + "\n\n" + MdTable({"hardware", "status", "rms (dB)", "targets", "reason"}, srows) +
                        "\n## Parameters\n\n" + params_md + "\n## Modal errors\n\n" + modal_md;
  for (const auto& [name, md] : table_files) summary += "\n## " + name + " across the hardware\n\n" + md;
  if (!diag_md.empty()) summary += "\n## Diagnosis of the jobs that miss their targets\n\n" + diag_md;
  WriteFileAtomically((dir / "parameters.csv").string(), csv);
  WriteFileAtomically((dir / "parameters.md").string(), "# Parameters across the hardware\n\n" + params_md);
  WriteFileAtomically((dir / "modal_errors.csv").string(), mcsv);
  WriteFileAtomically((dir / "modal_errors.md").string(), "# Modal errors across the hardware\n\n" + modal_md);
  WriteFileAtomically((dir / "summary.md").string(), summary);
  WriteFileAtomically((dir / "batch.json").string(), b.dump(2) + "\n");
  // the manifest last: every file of DIR but the lock and the job folders' staging
  std::vector<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string rel = fs::relative(e.path(), dir).generic_string();
    if (!e.is_regular_file() || rel == "manifest.json" || rel.find(".staging-") != std::string::npos ||
        rel.find(".replaced-") != std::string::npos || fs::path(rel).filename().string().rfind(".", 0) == 0) {
      continue;
    }
    files.push_back(rel);
  }
  std::sort(files.begin(), files.end());
  std::vector<std::string> inputs = {config.source};
  const std::string status = outcome.interrupted ? "interrupted" : (outcome.failures() > 0 ? "complete with failures" : "complete");
  WriteFileAtomically((dir / "manifest.json").string(), ManifestJson("batch", status, files, inputs));
  return summary;
}

}  // namespace ttfit::batch
