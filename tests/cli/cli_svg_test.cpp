// `vigil optimize --svg DIR` through the real binary: one well-formed figure per worker.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "tests/support/shell_run.h"
#include "tests/support/xml_check.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using vigil::test::run_shell;
using vigil::test::slurp;

}  // namespace

TEST_CASE("vigil optimize --svg writes DIR/<worker>.svg for every worker", "[cli][svg]") {
  const fs::path dir = fs::temp_directory_path() / ("vigil-svg-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  std::ifstream in(fs::path(VIGIL_SOURCE_DIR) / "examples" / "optimize-three-nights.json");
  json request = json::parse(in);
  json second = request["workers"][0];
  second["id"] = "..";  // a valid id that must not become a path component
  second["shifts"].erase(2);
  request["workers"].push_back(second);
  fs::create_directories(dir);
  std::ofstream(dir / "request.json") << request.dump();

  const fs::path out_dir = dir / "figures" / "nested";
  const int code =
      run_shell(std::string("'") + VIGIL_BINARY + "' optimize '" + (dir / "request.json").string() + "' --svg '" +
                out_dir.string() + "' >'" + (dir / "plan.json").string() + "' 2>'" + (dir / "err").string() + "'");
  INFO(slurp(dir / "err"));
  REQUIRE(code == 0);
  const json plan = json::parse(slurp(dir / "plan.json"));
  CHECK(plan["workers"].size() == 2);
  REQUIRE(fs::exists(out_dir / "night-nurse.svg"));
  REQUIRE(fs::exists(out_dir / "_...svg"));
  std::size_t files = 0;
  for (const auto& entry : fs::directory_iterator(out_dir)) files += entry.path().extension() == ".svg";
  CHECK(files == 2);
  const auto nurse = vigil::test::parse_xml(slurp(out_dir / "night-nurse.svg"));
  CHECK(vigil::test::with_class(nurse, "rect", "shift").size() == 3);
  const auto dots = vigil::test::parse_xml(slurp(out_dir / "_...svg"));
  CHECK(vigil::test::with_class(dots, "rect", "shift").size() == 2);

  // An unwritable target: exit status 1 with a message, not a crash.
  std::ofstream(dir / "a-file") << "x";
  const int bad =
      run_shell(std::string("'") + VIGIL_BINARY + "' optimize '" + (dir / "request.json").string() + "' --svg '" +
                (dir / "a-file").string() + "' >/dev/null 2>'" + (dir / "err2").string() + "'");
  CHECK(bad == 1);
  CHECK_THAT(slurp(dir / "err2"), Catch::Contains("cannot create"));
  fs::remove_all(dir);
}
