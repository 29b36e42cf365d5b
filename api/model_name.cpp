#include "api/model_name.h"

namespace vigil::api {

std::optional<ModelKind> model_from_name(std::string_view name) {
  if (name == "hybrid_pr") return ModelKind::kHybridPr;
  if (name == "full_pr") return ModelKind::kFullPr;
  if (name == "three_process") return ModelKind::kThreeProcess;
  return std::nullopt;
}

std::string_view model_to_name(ModelKind model) {
  switch (model) {
    case ModelKind::kHybridPr: return "hybrid_pr";
    case ModelKind::kFullPr: return "full_pr";
    case ModelKind::kThreeProcess: return "three_process";
  }
  return "hybrid_pr";  // unreachable: every enumerator is handled above
}

}  // namespace vigil::api
