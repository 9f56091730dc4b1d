#include "server/pipelines/registry.h"

#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>

#include "core/common/strings.h"
#include "server/pipelines/district_job.h"
#include "server/pipelines/reconstruct_job.h"
#include "server/pipelines/repair_job.h"
#include "server/pipelines/route_job.h"

namespace vantage::server {

const std::vector<JobKind>& JobKinds() {
  // The one list of job types. Add a job type here (docs/architecture.md).
  static const std::vector<JobKind>* const kinds = new std::vector<JobKind>{
      RouteJobKind(),
      RepairJobKind(),
      ReconstructJobKind(),
  };
  return *kinds;
}

const std::vector<JobKind>& InternalJobKinds() {
  static const std::vector<JobKind>* const kinds = new std::vector<JobKind>{
      RepairTileJobKind(),
  };
  return *kinds;
}

absl::StatusOr<const JobKind*> FindJobKind(v1::JobType type) {
  std::string known;
  for (const JobKind& k : JobKinds()) {
    if (k.type == type) return &k;
    known += (known.empty() ? "" : ", ") + v1::JobType_Name(k.type);
  }
  return params::FieldError(
      "type", StrCat("must be one of ", known, ", got ",
                     v1::JobType_Name(type).empty() ? std::to_string(type)
                                                    : v1::JobType_Name(type)));
}

const JobKind* FindJobKind(std::string_view name) {
  for (const JobKind& k : JobKinds()) {
    if (k.name == name) return &k;
  }
  for (const JobKind& k : InternalJobKinds()) {
    if (k.name == name) return &k;
  }
  return nullptr;
}

namespace {

std::string RolesText(const JobKind& kind) {
  std::string out;
  for (const auto& r : kind.roles) {
    std::string kinds(SceneKindName(r.kind));
    for (const auto k : r.other_kinds)
      kinds += StrCat(" or ", SceneKindName(k));
    out += StrCat(out.empty() ? "" : ", ", r.name, " (", kinds,
                  r.optional ? ", optional" : "", ")");
  }
  return out;
}

bool FormatFits(const SceneRole& role, const std::string& format) {
  if (role.formats.empty()) return true;
  for (const auto& f : role.formats) {
    if (f == format) return true;
  }
  return false;
}

}  // namespace

absl::StatusOr<std::vector<storage::SceneRecord>> AssignSceneRoles(
    const JobKind& kind, std::vector<storage::SceneRecord> scenes) {
  const size_t required = RequiredRoleCount(kind.roles);
  if (scenes.size() < required || scenes.size() > kind.roles.size()) {
    return params::FieldError(
        "scene_ids",
        StrCat("a ", kind.name, " job takes ",
               required == kind.roles.size()
                   ? StrCat(required)
                   : StrCat(required, " to ", kind.roles.size()),
               " scene(s): ", RolesText(kind), "; got ", scenes.size()));
  }
  std::vector<storage::SceneRecord> by_role;
  std::vector<bool> used(scenes.size(), false);
  const SceneRole* skipped = nullptr;  // an optional role left out
  for (size_t r = 0; r < kind.roles.size(); ++r) {
    const SceneRole& role = kind.roles[r];
    bool found = false;
    // The first unused scene of the role's kind whose format fits; a scene
    // of the kind in a wrong format is only an error when no other fits.
    const storage::SceneRecord* wrong_format = nullptr;
    for (size_t s = 0; s < scenes.size() && !found; ++s) {
      if (used[s] || !role.Accepts(scenes[s].kind)) continue;
      if (!FormatFits(role, scenes[s].format)) {
        if (wrong_format == nullptr) wrong_format = &scenes[s];
        continue;
      }
      if (skipped != nullptr) {
        return absl::FailedPreconditionError(
            StrCat("scene '", scenes[s].id, "' is the ", role.name, " of a ",
                   kind.name, " job, which also needs the ", skipped->name));
      }
      by_role.push_back(std::move(scenes[s]));
      used[s] = true;
      found = true;
    }
    if (!found && wrong_format != nullptr) {
      return absl::FailedPreconditionError(StrCat(
          "scene '", wrong_format->id, "' is ", wrong_format->format, "; the ",
          role.name, " of a ", kind.name, " job must be one of ",
          fmt::format("{}", fmt::join(role.formats, ", "))));
    }
    if (!found && role.optional) {
      skipped = &role;
      continue;
    }
    if (!found) {
      std::string got;
      for (size_t s = 0; s < scenes.size(); ++s) {
        if (!used[s])
          got += StrCat(got.empty() ? "" : ", ", "'", scenes[s].id, "' (",
                        SceneKindName(scenes[s].kind), ")");
      }
      return absl::FailedPreconditionError(
          StrCat("a ", kind.name, " job takes ", RolesText(kind), "; no ",
                 SceneKindName(role.kind), " scene for the ", role.name,
                 " among ", got.empty() ? std::string("none left") : got));
    }
  }
  for (size_t s = 0; s < scenes.size(); ++s) {
    if (!used[s]) {
      return absl::FailedPreconditionError(
          StrCat("scene '", scenes[s].id, "' (", SceneKindName(scenes[s].kind),
                 ") fits no role of a ", kind.name, " job: ", RolesText(kind)));
    }
  }
  if (kind.check_scenes) {
    if (absl::Status s = kind.check_scenes(by_role); !s.ok()) return s;
  }
  return by_role;
}

absl::StatusOr<const google::protobuf::Message*> SubmittedParams(
    const v1::SubmitJobRequest& request, const JobKind& kind) {
  const auto* oneof = request.GetDescriptor()->FindOneofByName("params");
  const auto* set =
      request.GetReflection()->GetOneofFieldDescriptor(request, oneof);
  if (set == nullptr) {
    return google::protobuf::MessageFactory::generated_factory()->GetPrototype(
        kind.params_message);
  }
  if (set->name() != kind.name) {
    return params::FieldError(set->name(),
                              StrCat("a ", kind.name, " job takes ", kind.name,
                                     " params, not ", set->name()));
  }
  return &request.GetReflection()->GetMessage(request, set);
}

absl::Status SetJobParams(const JobKind& kind, const std::string& params_json,
                          v1::Job* job) {
  const auto* field = job->GetDescriptor()->FindFieldByName(kind.name);
  // An internal kind (repair_tile) shows its params in the field of the
  // public kind whose params message it shares.
  for (int i = 0; field == nullptr && i < job->GetDescriptor()->field_count();
       ++i) {
    const auto* f = job->GetDescriptor()->field(i);
    if (f->message_type() == kind.params_message) field = f;
  }
  if (field == nullptr)
    return absl::InternalError(
        StrCat("Job has no params field '", kind.name, "'"));
  return FromJson(params_json, job->GetReflection()->MutableMessage(job, field),
                  /*lenient=*/true);
}

namespace {

double TotalWeight(const JobKind& kind) {
  double total = 0;
  for (const auto& s : kind.stages) total += s.weight;
  return total;
}

}  // namespace

double OverallProgress::Report(std::string_view stage, double fraction) {
  size_t at = kind_.stages.size();
  for (size_t i = 0; i < kind_.stages.size(); ++i) {
    if (kind_.stages[i].name == stage) at = i;
  }
  if (at == kind_.stages.size()) return overall_;  // not a stage of the kind
  if (stage_ != SIZE_MAX && at < stage_) return overall_;  // went back
  if (stage_ == SIZE_MAX || at > stage_) {
    // A new stage: what is left of the job goes to it and the stages after
    // it (all of them when none was skipped).
    double rest = 0;
    for (size_t i = at; i < kind_.stages.size(); ++i)
      rest += kind_.stages[i].weight;
    stage_ = at;
    base_ = overall_;
    scale_ = rest > 0 ? (1.0 - base_) / rest : 0.0;
  }
  const double f =
      std::isfinite(fraction) ? std::clamp(fraction, 0.0, 1.0) : 0.0;
  const double v = base_ + scale_ * kind_.stages[at].weight * f;
  overall_ = std::max(overall_, std::min(v, kMaxRunningOverall));
  return overall_;
}

void Describe(const JobKind& kind, v1::JobTypeDescription* out) {
  out->set_type(kind.type);
  out->set_name(kind.name);
  out->set_title(kind.title);
  out->set_description(kind.description);
  out->set_params_message(kind.params_message->full_name());
  for (const auto& r : kind.roles) {
    auto* role = out->add_scene_roles();
    role->set_name(r.name);
    role->set_kind(SceneKindToProto(r.kind));
    for (const auto& f : r.formats) role->add_formats(f);
    role->set_description(r.description);
    for (const auto k : r.other_kinds)
      role->add_other_kinds(SceneKindToProto(k));
    role->set_optional(r.optional);
  }
  for (const auto& p : kind.params) {
    auto* d = out->add_params();
    d->set_name(p.name);
    d->set_type(std::string(params::ParamTypeName(p.type)));
    d->set_unit(p.unit);
    d->set_default_value(p.DefaultText());
    d->set_range(p.RangeText());
    for (const auto& c : p.choices) d->add_choices(c);
    d->set_description(p.help);
  }
  const double total = TotalWeight(kind);
  for (const auto& s : kind.stages) {
    out->add_stages(s.name);
    out->add_stage_weights(s.weight / total);
  }
}

std::string JobTypesMarkdown() {
  std::string md =
      "# Job types\n\n"
      "Generated from the server's job-kind registry and the core parameter "
      "tables "
      "(`vantaged --print-job-types-markdown`); a test fails when this file "
      "and the code disagree. "
      "The same data is served by `DescribeJobTypes` and printed by `vantage "
      "job types`.\n";
  for (const JobKind& k : JobKinds()) {
    md += StrCat("\n## `", k.name, "` (", v1::JobType_Name(k.type),
                 "): ", k.title, "\n\n", k.description, "\n\n");
    md += "| scene role | kind | formats | meaning |\n|---|---|---|---|\n";
    for (const auto& r : k.roles) {
      std::string kinds = v1::SceneKind_Name(SceneKindToProto(r.kind));
      for (const auto k : r.other_kinds)
        kinds += StrCat(", ", v1::SceneKind_Name(SceneKindToProto(k)));
      md += StrCat("| `", r.name, "`", r.optional ? " (optional)" : "", " | ",
                   kinds, " | ",
                   r.formats.empty()
                       ? std::string("any")
                       : fmt::format("{}", fmt::join(r.formats, ", ")),
                   " | ", r.description, " |\n");
    }
    const double total = TotalWeight(k);
    std::string stages;
    for (const auto& st : k.stages) {
      stages += StrCat(stages.empty() ? "" : ", ", "`", st.name, "` ",
                       fmt::format("{:.0f} %", 100 * st.weight / total));
    }
    md += StrCat(
        "\nStages, in order, with their share of the job's overall "
        "progress: ",
        stages, ".\n");
    md += StrCat("\nParams (`", k.params_message->full_name(),
                 "`, `--set name=value`):\n\n");
    md +=
        "| param | type | unit | default | range | meaning "
        "|\n|---|---|---|---|---|---|\n";
    for (const auto& p : k.params) {
      std::string type(params::ParamTypeName(p.type));
      if (!p.choices.empty())
        type = StrCat("enum: ", fmt::format("{}", fmt::join(p.choices, ", ")));
      md +=
          StrCat("| `", p.name, "` | ", type, " | ", p.unit, " | ",
                 p.DefaultText(), " | ", p.RangeText(), " | ", p.help, " |\n");
    }
  }
  return md;
}

}  // namespace vantage::server
