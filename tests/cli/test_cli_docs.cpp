// docs/cli.md cannot fall behind the binary: every subcommand and every option that
// `ect --options-json` lists must be documented there, under the subcommand's own heading
// (or that of the command it belongs to: the options of `ect analyze pdf` may sit in the
// `ect analyze` section), in a line that names the option in backticks and, if --help
// shows a default, also gives that default in backticks.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "support/support.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kEct = ect::test::ect_program();
const std::string kDoc = ect::test::source_path("docs/cli.md");

std::string slurp(const std::string& path) { return ect::test::read_text(path); }

nlohmann::json options_dump() {
  const fs::path out = fs::temp_directory_path() / ("ect-docs-options-" + std::to_string(::getpid()) + ".json");
  const int status = std::system((kEct + " --options-json >" + out.string()).c_str());
  EXPECT_EQ(WEXITSTATUS(status), 0);
  const std::string text = slurp(out.string());
  fs::remove(out);
  return nlohmann::json::parse(text);
}

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);) lines.push_back(l);
  return lines;
}

// Markdown heading level of a line ("## x" -> 2), 0 if not a heading.
int heading_level(const std::string& line) {
  std::size_t n = 0;
  while (n < line.size() && line[n] == '#') ++n;
  return n > 0 && n < line.size() && line[n] == ' ' ? static_cast<int>(n) : 0;
}

// The lines of the section whose heading names "`ect <command>`" (up to the next heading
// of the same or a higher level); empty if there is no such heading.
std::vector<std::string> section(const std::vector<std::string>& lines, const std::string& command) {
  const std::string name = "`ect " + command + "`";
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const int level = heading_level(lines[i]);
    if (level == 0 || lines[i].find(name) == std::string::npos) continue;
    std::vector<std::string> out;
    for (std::size_t k = i + 1; k < lines.size(); ++k) {
      const int l = heading_level(lines[k]);
      if (l != 0 && l <= level) break;
      out.push_back(lines[k]);
    }
    return out;
  }
  return {};
}

}  // namespace

TEST(InvariantCliDocs, EverySubcommandAndOptionIsDocumentedWithItsDefault) {
  const std::string doc = slurp(kDoc);
  ASSERT_FALSE(doc.empty()) << kDoc << " is missing or empty";
  const auto lines = split_lines(doc);
  const auto dump = options_dump();
  ASSERT_GT(dump.size(), 10u);  // the walk saw the subcommands
  std::size_t options_checked = 0;
  for (const auto& cmd : dump) {
    const std::string command = cmd["command"];  // "analyze pdf" for nested subcommands
    SCOPED_TRACE("ect " + command);
    EXPECT_NE(doc.find("`ect " + command + "`"), std::string::npos) << "subcommand not named in docs/cli.md";
    // The section of the command, else of the nearest enclosing command that has one.
    std::vector<std::string> body;
    for (std::string c = command; body.empty();) {
      body = section(lines, c);
      const auto space = c.rfind(' ');
      if (space == std::string::npos) break;
      c = c.substr(0, space);
    }
    ASSERT_FALSE(body.empty()) << "no heading naming `ect " << command << "` (or its parent) in docs/cli.md";
    for (const auto& opt : cmd["options"]) {
      const std::string name = opt["name"];
      const std::string shown = opt["default"];
      const bool has_default = !shown.empty() && !opt["flag"].get<bool>();
      SCOPED_TRACE(name);
      bool named = false, with_default = false;
      for (const auto& l : body) {
        if (l.find("`" + name + "`") == std::string::npos) continue;
        named = true;
        if (l.find("`" + shown + "`") != std::string::npos) with_default = true;
      }
      EXPECT_TRUE(named) << "option not documented in its section of docs/cli.md";
      if (named && has_default)
        EXPECT_TRUE(with_default) << "docs/cli.md does not give the default --help shows: " << shown;
      ++options_checked;
    }
  }
  EXPECT_GT(options_checked, 100u);
}
