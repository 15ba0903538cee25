#include "harness/experiment/resume.hpp"

#include <fmt/format.h>

#include "harness/core/kernel.hpp"
#include "harness/experiment/provenance.hpp"
#include "harness/experiment/runner.hpp"

namespace drc {

namespace {

using nlohmann::json;

// The keys (dotted) where two resolved cases differ, joined by '+', to name the reason.
void differences(const json& a, const json& b, const std::string& prefix, std::string& out) {
  const auto add = [&](const std::string& key) { out += (out.empty() ? "" : "+") + key; };
  if (a.is_object() && b.is_object()) {
    for (auto it = a.begin(); it != a.end(); ++it) {
      if (!b.contains(it.key())) {
        add(prefix + it.key());
      } else {
        differences(it.value(), b[it.key()], prefix + it.key() + ".", out);
      }
    }
    for (auto it = b.begin(); it != b.end(); ++it)
      if (!a.contains(it.key())) add(prefix + it.key());
  } else if (a != b) {
    add(prefix.empty() ? "case" : prefix.substr(0, prefix.size() - 1));
  }
}

std::string first_difference(const json& a, const json& b) {
  std::string out;
  differences(a, b, "", out);
  return out;
}

}  // namespace

json resolved_case(const Config& config, const Case& c) {
  const SceneSetup& scene = config.scenes[c.scene];
  VolumeSource src = scene.source;
  if (!scene.has_fixed_dims) src.dims = c.dims;
  const RenderParams& p = c.params;
  json params = {{"threshold", p.threshold},
                 {"early_termination", p.early_termination},
                 {"skip", skip_name(p)},
                 {"step", p.step},
                 {"refine", p.refine}};
  StageTimes all;
  all.normals_ran = all.warp_ran = all.shade_ran = true;
  const TimingSpec& t = config.timing;
  json resolved = {{"id", c.id},
                   {"source", src.describe()},
                   {"dims", c.dims},
                   {"kernel", c.kernel},
                   {"direction", c.direction()},
                   {"precision", c.view.quantize ? c.precision : 0},
                   {"threads", c.threads},
                   {"grain", c.grain},
                   {"partitioner", partitioner_name(c.partitioner)},
                   {"params", params},
                   {"effects", effects_json(p, c.effects, all)},
                   {"size", c.size},
                   {"supersample", c.supersample},
                   {"timing",
                    {{"repetitions", t.repetitions},
                     {"max_repetitions", t.max_repetitions},
                     {"ci_fraction", t.ci_fraction},
                     {"iterations", t.min_time_s > 0 ? 0 : t.iterations},
                     {"min_time_s", t.min_time_s},
                     {"warmup_s", t.warmup_s}}},
                   {"verify", config.verify},
                   {"verify_max_voxels", config.verify_max_voxels},
                   {"accuracy", config.accuracy},
                   {"images", !config.images_dir.empty()}};
  // Named only when they are not the default, so that records stored before rounds and
  // threshold changes existed (one pass, the same measurement) still resume.
  if (t.rounds > 1) resolved["timing"]["rounds"] = t.rounds;
  if (t.threshold_change != 0) resolved["timing"]["threshold_change"] = t.threshold_change;
  return resolved;
}

std::string ResumePlan::summary() const {
  std::string why;
  for (const auto& [reason, n] : reasons)
    why += fmt::format("{}{} {}", why.empty() ? "" : ", ", n, reason);
  std::string s = fmt::format("{} reused, {} to measure", reused, to_measure);
  if (!why.empty()) s += " (" + why + ")";
  if (!previous_note.empty()) s += "; " + previous_note;
  return s;
}

ResumePlan plan_resume(const Config& config, const json& previous, const json& context,
                       bool force) {
  ResumePlan plan;
  std::map<std::string, const json*> stored;
  if (previous.is_object()) {
    const int version = previous.value("schema_version", 0);
    if (version != kResultsSchemaVersion) {
      plan.previous_note = fmt::format(
          "the previous file has schema_version {} (this drc writes {}): nothing reused", version,
          kResultsSchemaVersion);
    } else if (previous.value("experiment", std::string()) != config.experiment) {
      plan.previous_note = "the previous file is another experiment's: nothing reused";
    } else if (previous.contains("cases") && previous["cases"].is_array()) {
      for (const json& rec : previous["cases"])
        if (rec.is_object() && rec.contains("id") && rec["id"].is_string())
          stored[rec["id"].get<std::string>()] = &rec;
    }
  }
  for (const Case& c : config.cases) {
    json reuse, reuse_ctx;
    std::string reason;
    const auto it = stored.find(c.id);
    if (force) {
      reason = "forced (--force)";
    } else if (it == stored.end()) {
      reason = "new";
    } else {
      const json& rec = *it->second;
      const json key = resolved_case(config, c);
      const json ctx = context_of(previous, rec);
      if (!rec.contains("case") || rec["case"] != key) {
        reason = "with other " +
                 (rec.contains("case") ? first_difference(rec["case"], key) : std::string("case"));
      } else if (ctx.is_null()) {
        reason = "without a context";
      } else if (const std::string d = context_difference(ctx, context); !d.empty()) {
        reason = "measured with other " + d;
      } else {
        reuse = rec;
        reuse_ctx = ctx;
      }
    }
    if (reuse.is_null()) {
      ++plan.reasons[reason];
      ++plan.to_measure;
    } else {
      ++plan.reused;
    }
    plan.reuse.push_back(std::move(reuse));
    plan.reuse_context.push_back(std::move(reuse_ctx));
  }
  return plan;
}

}  // namespace drc
