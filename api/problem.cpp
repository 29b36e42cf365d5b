#include "api/problem.h"

#include <utility>

namespace vigil::api {

namespace {

constexpr std::string_view kTypeBase = "https://vigil.dev/problems/";

// The document's "detail": the first error, and how many more there are.
std::string summarize(const std::vector<FieldError>& errors) {
  if (errors.empty()) return "";
  const FieldError& first = errors.front();
  std::string s = first.pointer.empty() ? first.detail : first.pointer + ": " + first.detail;
  if (errors.size() > 1) {
    const std::size_t more = errors.size() - 1;
    s += " (and " + std::to_string(more) + (more == 1 ? " more error)" : " more errors)");
  }
  return s;
}

}  // namespace

std::string pointer_append(std::string_view pointer, std::string_view token) {
  std::string out(pointer);
  out += '/';
  for (char c : token) {
    if (c == '~') out += "~0";
    else if (c == '/') out += "~1";
    else out += c;
  }
  return out;
}

std::string pointer_append(std::string_view pointer, std::size_t index) {
  return std::string(pointer) + '/' + std::to_string(index);
}

ProblemError::ProblemError(std::string type, std::string title, int status,
                           std::vector<FieldError> errors)
    : std::runtime_error(summarize(errors)),
      type_(std::move(type)),
      title_(std::move(title)),
      status_(status),
      errors_(std::move(errors)) {}

nlohmann::json ProblemError::to_json() const {
  nlohmann::json errors = nlohmann::json::array();
  for (const FieldError& e : errors_) errors.push_back({{"pointer", e.pointer}, {"detail", e.detail}});
  return {{"type", type_}, {"title", title_}, {"status", status_}, {"detail", what()}, {"errors", errors}};
}

InvalidRequest::InvalidRequest(std::vector<FieldError> errors)
    : ProblemError(std::string(kTypeBase) + "invalid-request", "Invalid request", 422, std::move(errors)) {}

MalformedJson::MalformedJson(std::string parser_message)
    : ProblemError(std::string(kTypeBase) + "malformed-json", "Malformed JSON", 400,
                   {{"", std::move(parser_message)}}) {}

SolverFailure::SolverFailure(std::string solver_message)
    : ProblemError(std::string(kTypeBase) + "solver-failure", "Solver failure", 500,
                   {{"", std::move(solver_message)}}) {}

void Problems::add(std::string pointer, std::string detail) {
  errors_.push_back({std::move(pointer), std::move(detail)});
}

void Problems::throw_if_any() const {
  if (!errors_.empty()) throw InvalidRequest(errors_);
}

}  // namespace vigil::api
